"""The scripted demonstration of the toolbox assembly: each primitive as an IK-planned motion.

The building blocks (reach, pick, place, gripper ramps, with the demonstrator's natural noise)
are ``envs.demonstrator.ScriptedDemonstrator``'s; this module says which of them each
primitive is, for the scene's current state (``take_*`` goes to the item the dispenser
presents now).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from envs.demonstrator import ScriptedDemonstrator
from envs.toolbox.scene import HANDOVER_CENTER, HANDOVER_TOP_M, ITEMS, ToolboxScene
from primitives.hand import GRIPPER_CLOSED_M, GRIPPER_OPEN_M


def scripted_motions(
    scene: ToolboxScene, demo: ScriptedDemonstrator
) -> dict[str, Callable[[], NDArray[np.float64]]]:
    """Primitive name -> its scripted motion (control rows), planned when called."""
    open_m, closed_m = GRIPPER_OPEN_M, GRIPPER_CLOSED_M
    handover = np.array([*HANDOVER_CENTER, 0.0])

    def take(kind: str) -> Callable[[], NDArray[np.float64]]:
        return lambda: demo.pick(ITEMS[kind][scene.presented[kind]], kind)

    def give(kind: str) -> Callable[[], NDArray[np.float64]]:
        return lambda: demo.place(handover, kind, HANDOVER_TOP_M)

    return {
        "take_board": take("board"),
        "take_screw": take("screw"),
        "give_board": give("board"),
        "give_screw": give("screw"),
        "home": demo.home,
        "close_board": lambda: demo.gripper(closed_m),
        "open_board": lambda: demo.gripper(open_m),
        "close_screw": lambda: demo.gripper(closed_m),
        "open_screw": lambda: demo.gripper(open_m),
    }
