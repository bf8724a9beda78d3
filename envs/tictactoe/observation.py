"""The observations of the tic-tac-toe turn, shared by the physics envs and their twins.

Pure numpy and Gymnasium (no MuJoCo): ``envs.tictactoe.env`` and the v0 twin build their
observation space from :func:`observation_layout` and write their symbolic fields with
:func:`encode_symbolic`; ``envs.tictactoe.env_v1`` and the v1 twin use
:func:`observation_layout_v1` and :func:`encode_symbolic_v1`. Each side encodes the facts it
reads: the simulation, or the twin's symbolic state.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable

import numpy as np
from numpy.typing import NDArray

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


def encode_symbolic(
    layout: ObservationLayout, held: str | None, cells: Iterable[str | None]
) -> NDArray[np.float64]:
    """v0's facts as its observation entries ``held`` and ``occupied_cells`` (the class
    docstring of ``TicTacToeTurnEnv``).

    Args:
        layout: :func:`observation_layout`.
        held: the stone the gripper holds (a name of :data:`STONES`), or None.
        cells: per stone, the board cell it lies flat in (a name of :data:`CELL_NAMES`) or None.

    Returns:
        (layout.size,) these entries filled, every other entry 0.
    """
    return _encode_stones(layout, STONES, held, CELL_NAMES, cells)


def _encode_stones(
    layout: ObservationLayout,
    robot_stones: tuple[str, ...],
    held: str | None,
    cell_names: tuple[str, ...],
    cells: Iterable[str | None],
) -> NDArray[np.float64]:
    """The ``held`` flags of ``robot_stones`` and the ``occupied_cells`` flags of
    ``cell_names`` (both versions), every other entry 0."""
    obs = np.zeros(layout.size)
    obs[layout["held"]] = [held == stone for stone in robot_stones]
    for cell in cells:
        if cell is not None:
            obs[layout["occupied_cells"].start + cell_names.index(cell)] = 1.0
    return obs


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


def encode_symbolic_v1(
    layout: ObservationLayout,
    held: str | None,
    stocked: Collection[str],
    cells: Iterable[str | None],
) -> NDArray[np.float64]:
    """v1's facts as its observation entries ``held``, ``stocked_sources`` and
    ``occupied_cells`` (the class docstring of ``TicTacToeTurnV1Env``).

    Args:
        layout: :func:`observation_layout_v1`.
        held: the stone the gripper holds (a name of :data:`STONES_V1`; only the robot's
            stones are flagged), or None.
        stocked: the sources (of ``SOURCES``) at which a stone lies.
        cells: per stone on the board, the cell (of ``CELLS``) it lies flat in, or None.

    Returns:
        (layout.size,) these entries filled, every other entry 0.
    """
    obs = _encode_stones(layout, ROBOT_STONES, held, CELLS, cells)
    obs[layout["stocked_sources"]] = [source in stocked for source in SOURCES]
    return obs
