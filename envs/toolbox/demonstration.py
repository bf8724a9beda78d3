"""The scripted demonstration of the toolbox assembly: each primitive as an IK-planned motion.

The building blocks (reach, pick, place, gripper ramps, with the demonstrator's natural noise)
are ``envs.demonstrator.ScriptedDemonstrator``'s; this module says which of them each
primitive is, for the scene's current state (``take_*`` goes to the item the dispenser
presents now). :func:`scripted_motions_v1` is ``ToolboxAssembly-v1``'s: the hand turns with the
board it takes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from envs.demonstrator import ScriptedDemonstrator
from envs.supply import half_turn_yaw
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


def scripted_motions_v1(
    scene: ToolboxScene, demo: ScriptedDemonstrator
) -> dict[str, Callable[[], NDArray[np.float64]]]:
    """``ToolboxAssembly-v1``'s primitives (``envs.toolbox.scene_v1``): as v0's, but
    ``take_board`` turns the hand by the board's yaw. (The screw grasp is v0's: the pads close
    on the screw's head, which collides in v1.)"""
    motions = scripted_motions(scene, demo)

    def take_board() -> NDArray[np.float64]:
        body = ITEMS["board"][scene.presented["board"]]
        yaw = half_turn_yaw(scene.data.xmat[scene.model.body(body).id])
        return demo.pick(body, "board", yaw=yaw)

    motions["take_board"] = take_board
    return motions
