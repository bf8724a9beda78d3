"""The scripted demonstration of the tic-tac-toe turn: each primitive as an IK-planned motion.

The building blocks (reach, pick, place, gripper ramps, with the demonstrator's natural noise)
are ``envs.demonstrator.ScriptedDemonstrator``'s; this module says which of them each
primitive is, for the scene's current state.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from envs.demonstrator import ScriptedDemonstrator
from envs.tictactoe.scene import BOARD_TOP_M, TicTacToeScene
from primitives.hand import GRIPPER_CLOSED_M, GRIPPER_OPEN_M


def scripted_motions(
    scene: TicTacToeScene, demo: ScriptedDemonstrator
) -> dict[str, Callable[[], NDArray[np.float64]]]:
    """Primitive name -> its scripted motion (control rows), planned when called."""
    open_m, closed_m = GRIPPER_OPEN_M, GRIPPER_CLOSED_M

    def place(cell: str) -> Callable[[], NDArray[np.float64]]:
        return lambda: demo.place(scene.site_position(cell), "stone", BOARD_TOP_M)

    return {
        "pick_near": lambda: demo.pick("stone_near", "stone"),
        "pick_far": lambda: demo.pick("stone_far", "stone"),
        "place_left": place("left"),
        "place_right": place("right"),
        "home": demo.home,
        "close": lambda: demo.gripper(closed_m),
        "open": lambda: demo.gripper(open_m),
    }
