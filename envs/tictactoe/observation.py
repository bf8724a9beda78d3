"""The observation layout of the tic-tac-toe turn, shared by the physics env and its twin.

Pure numpy and Gymnasium (no MuJoCo): ``envs.tictactoe.env`` and ``envs.tictactoe.twin`` build
their observation space from :func:`observation_layout`.
"""

from __future__ import annotations

from envs.layout import ObservationLayout, flag_field, pose_field, robot_fields
from envs.tictactoe.logic import PRIMITIVES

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
