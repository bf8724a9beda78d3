"""The observation layouts of the tic-tac-toe turn, shared by the physics envs and their twins.

Pure numpy and Gymnasium (no MuJoCo): ``envs.tictactoe.env`` and the v0 twin build their
observation space from :func:`observation_layout`, ``envs.tictactoe.env_v1`` and the v1 twin
from :func:`observation_layout_v1`.
"""

from __future__ import annotations

from envs.layout import ObservationLayout, flag_field, pose_field, robot_fields
from envs.tictactoe.logic import CELLS, PRIMITIVES, PRIMITIVES_V1, SOURCES

STONES = ("stone_near", "stone_far")
#: Board cell index -> name; cells are row-major over (board x, board y), 9 cm each.
CELL_NAMES = tuple({3: "right", 5: "left"}.get(i, f"cell{i}") for i in range(9))

SYMBOLIC_FIELDS: tuple[str, ...] = (
    "gripper_command",
    "held",
    "occupied_cells",
    "previous_primitive",
    "progress",
)
"""The fields the twin fills (the commanded gripper opening is symbolic: open or closed)."""


def observation_layout() -> ObservationLayout:
    """The 49 entries of ``MPGrammar/TicTacToeTurn-v0``'s observation (its class docstring)."""
    return ObservationLayout(
        [
            *robot_fields(),
            pose_field("stone_near_pose"),
            pose_field("stone_far_pose"),
            flag_field("held", len(STONES)),
            flag_field("occupied_cells", len(CELL_NAMES)),
            flag_field("previous_primitive", len(PRIMITIVES)),
            flag_field("progress", 1),
        ]
    )


# --- MPGrammar/TicTacToeTurn-v1 ----------------------------------------------------------------

#: The robot's red stones of v1 (one per source, ``ROBOT_STONES[i]`` at ``SOURCES[i]``) and the
#: blue stones that take cells at reset; the scene's bodies, in the order of ``stone_poses``.
ROBOT_STONES = ("stone_near", "stone_far")
BOARD_STONES = tuple(f"board_stone{i}" for i in range(6))
STONES_V1 = ROBOT_STONES + BOARD_STONES

SYMBOLIC_FIELDS_V1: tuple[str, ...] = (
    "gripper_command",
    "held",
    "stocked_sources",
    "occupied_cells",
    "previous_primitive",
    "progress",
)
"""The v1 fields the twin fills."""


def observation_layout_v1() -> ObservationLayout:
    """The 100 entries of ``MPGrammar/TicTacToeTurn-v1``'s observation (its class docstring)."""
    return ObservationLayout(
        [
            *robot_fields(),
            pose_field("stone_poses", len(STONES_V1)),
            flag_field("held", len(ROBOT_STONES)),
            flag_field("stocked_sources", len(SOURCES)),
            flag_field("occupied_cells", len(CELLS)),
            flag_field("previous_primitive", len(PRIMITIVES_V1)),
            flag_field("progress", 1),
        ]
    )
