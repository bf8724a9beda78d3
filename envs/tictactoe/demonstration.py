"""The scripted demonstration of the tic-tac-toe turn: each primitive as an IK-planned motion.

The building blocks (reach, pick, place, gripper ramps, with the demonstrator's natural noise)
are ``envs.demonstrator.ScriptedDemonstrator``'s; this module says which of them each
primitive is, for the scene's current state.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from envs.demonstrator import GRASP_HEIGHT_M, TRANSFER_HEIGHT_M, ScriptedDemonstrator
from envs.errors import EnvError
from envs.ik import HAND_DOWN
from envs.scenes import HOME_QPOS
from envs.supply import Supply
from envs.tictactoe.logic import CELLS, SOURCES, turn
from envs.tictactoe.scene import BOARD_TOP_M, TicTacToeScene, TicTacToeV1Scene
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


#: v1's carry and lift pause this long at the corners of their paths (above the target cell,
#: above the released stone). Demonstrations differ in timing, so a ProMP's mean blends the
#: corners of its demonstrations and cuts them; with the pause the blend stays near the corner,
#: and the learned place descends vertically onto a cell beside taken ones instead of sweeping
#: the held stone across them (without the pause, replays of the learned place pushed a stone
#: aside: the README's tic-tac-toe v1 section).
CORNER_PAUSE_S = 0.3


def scripted_motions_v1(
    scene: TicTacToeV1Scene, demo: ScriptedDemonstrator
) -> dict[str, Callable[[], NDArray[np.float64]]]:
    """The v1 primitives: a pick per source (the stone lying there now), a place per cell (up,
    across, pause, straight down), and a home that lifts straight up and pauses first."""

    def pick(supply: Supply) -> Callable[[], NDArray[np.float64]]:
        return lambda: demo.pick(supply.body(scene), "stone")

    def place(cell: str) -> Callable[[], NDArray[np.float64]]:
        target = scene.site_position(cell)

        def motion() -> NDArray[np.float64]:
            start = scene.hand_position()
            lift = np.array([start[0], start[1], TRANSFER_HEIGHT_M])
            above = demo.noisy(np.array([target[0], target[1], TRANSFER_HEIGHT_M]), 1.0)
            down = np.array([target[0], target[1], BOARD_TOP_M + GRASP_HEIGHT_M["stone"] + 0.006])
            down[:2] += demo.rng.normal(0.0, 0.002, 2)
            return demo.reach(
                [(demo.noisy(lift), 0.5), (above, 0.9), (above, CORNER_PAUSE_S), (down, 0.7)]
            )

        return motion

    def home() -> NDArray[np.float64]:
        start = scene.hand_position()
        up = demo.ik.solve(
            np.array([start[0], start[1], TRANSFER_HEIGHT_M]), HAND_DOWN, scene.robot_state()[:7]
        )
        home_qpos = HOME_QPOS + demo.rng.normal(0.0, 0.005, 7)
        return demo.move_joints([(up.qpos, 0.5), (up.qpos, CORNER_PAUSE_S), (home_qpos, 1.0)])

    motions = {supply.primitive: pick(supply) for supply in scene.supplies}
    motions.update({f"place_{cell}": place(cell) for cell in CELLS})
    motions["home"] = home
    motions["close"] = lambda: demo.gripper(GRIPPER_CLOSED_M)
    motions["open"] = lambda: demo.gripper(GRIPPER_OPEN_M)
    return motions


def choose_turn_v1(scene: TicTacToeV1Scene, rng: np.random.Generator) -> tuple[str, ...]:
    """A turn valid in the scene's situation, uniformly among them: a source holding a stone
    and a free cell, each uniformly (read from the stones' poses)."""
    sources = [source for source in SOURCES if scene.stone_at_source(source) is not None]
    free = [cell for cell in CELLS if not scene.cell_taken(cell)]
    if not sources or not free:
        raise EnvError("tictactoe-v1: no valid turn in this situation")
    return turn(str(rng.choice(sources)), str(rng.choice(free)))
