"""Symbolic logic of the tic-tac-toe turn: the primitives, the demonstrated turns, the outcome.

Pure Python, no MuJoCo: ``envs.tictactoe.env`` reduces the physical state after each primitive
to :class:`StoneState` facts and asks :func:`tictactoe_outcome` what they mean.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from envs.logic import Outcome

PRIMITIVES: tuple[str, ...] = (
    "pick_near",
    "pick_far",
    "place_left",
    "place_right",
    "home",
    "close",
    "open",
)
"""The action order of ``MPGrammar/TicTacToeTurn-v0``: action ``i`` executes ``names[i]``."""

TARGETS: tuple[str, ...] = ("left", "right")
"""The board's target cells of a turn."""

DEMONSTRATED_TURNS: tuple[tuple[str, ...], ...] = tuple(
    (pick, "close", place, "open", "home")
    for place in ("place_right", "place_left")
    for pick in ("pick_far", "pick_near")
)
"""The four turns of the paper's demonstrations (Fig. 4a), in the order the demonstrator cycles
through them."""


@dataclass(frozen=True, slots=True)
class StoneState:
    """The physical facts about one stone that decide a tic-tac-toe turn.

    Attributes:
        cell: the board cell the stone lies in (``"left"``, ``"right"`` or another cell's name),
            or ``None`` when it is not on the board.
        on_table: the stone is above the table top (not fallen to the floor).
        at_rest: the stone's speed is below the rest threshold.
        held: the gripper holds the stone.
        at_supply: the stone still lies at its supply position (it was never moved away).
    """

    cell: str | None
    on_table: bool = True
    at_rest: bool = True
    held: bool = False
    at_supply: bool = False


def tictactoe_outcome(
    stones: Sequence[StoneState],
    free_targets: Sequence[str],
    hand_open: bool,
    arm_at_home: bool,
) -> Outcome:
    """Reward and ending of ``TicTacToeTurn`` for one primitive.

    A valid turn (+1, terminated): a stone rests in a target cell that was free at the start of
    the episode, the hand is open and the arm is back at home. Failure (0, terminated): a stone
    fell off the table, or a stone that left its supply comes to rest outside the board. A stone
    resting in a non-target cell, or in a target cell while the arm is elsewhere, lets the
    episode go on.

    Args:
        stones: every stone of the scene.
        free_targets: the target cells that were free at reset.
        hand_open: the gripper is (commanded) open and holds nothing.
        arm_at_home: the arm's joints are within tolerance of the home keyframe.
    """
    if any(not stone.on_table for stone in stones):
        return Outcome({"turn": 0.0}, terminated=True, reason="stone_off_table")
    resting = [stone for stone in stones if stone.at_rest and not stone.held]
    if any(stone.cell is None and not stone.at_supply for stone in resting):
        return Outcome({"turn": 0.0}, terminated=True, reason="stone_outside_board")
    placed = any(stone.cell in free_targets for stone in resting)
    if placed and hand_open and arm_at_home:
        return Outcome({"turn": 1.0}, terminated=True, success=True, reason="valid_turn")
    return Outcome({"turn": 0.0})


# --- MPGrammar/TicTacToeTurn-v1: the full board, sources that may be empty ----------------------

SOURCES: tuple[str, ...] = ("near", "far")
"""The stone sources of v1 (``pick_near``, ``pick_far``)."""

CELLS: tuple[str, ...] = tuple(f"cell{i}" for i in range(9))
"""The board cells of v1, row-major over (board x, board y): ``cell0`` is nearest the robot on
its right, ``cell4`` the centre, ``cell8`` farthest on its left (v0's ``right`` is ``cell3``,
its ``left`` ``cell5``)."""

PRIMITIVES_V1: tuple[str, ...] = (
    *(f"pick_{source}" for source in SOURCES),
    *(f"place_{cell}" for cell in CELLS),
    "home",
    "close",
    "open",
)
"""The action order of ``MPGrammar/TicTacToeTurn-v1``."""


MAX_TAKEN_CELLS = 6
"""At most this many cells are taken at reset in v1."""


@dataclass(frozen=True, slots=True)
class SituationV1:
    """What a ``TicTacToeTurn-v1`` reset decides: which sources hold a robot stone, which cells
    are taken by earlier (blue) stones.

    Attributes:
        stocked: the sources holding a stone, in :data:`SOURCES` order (never empty).
        taken: the taken cells, in :data:`CELLS` order (at most :data:`MAX_TAKEN_CELLS`).
    """

    stocked: tuple[str, ...]
    taken: tuple[str, ...]


def draw_situation_v1(rng: np.random.Generator) -> SituationV1:
    """Draw a v1 situation: each non-empty subset of the sources with probability 1/3, then the
    number of taken cells uniformly in 0..:data:`MAX_TAKEN_CELLS` and which, uniformly.

    The physics scene (``envs.tictactoe.scene.TicTacToeV1Scene``) draws its situation with this
    function before the stones' poses, and the twin with it alone, so the same ``reset`` seed
    gives both the same situation.
    """
    subset = int(rng.integers(1, 2 ** len(SOURCES)))  # bit i: SOURCES[i] is stocked
    stocked = tuple(s for i, s in enumerate(SOURCES) if subset >> i & 1)
    n_taken = int(rng.integers(0, MAX_TAKEN_CELLS + 1))
    taken = sorted(int(i) for i in rng.choice(len(CELLS), n_taken, replace=False))
    return SituationV1(stocked, tuple(CELLS[i] for i in taken))


def turn(source: str, cell: str) -> tuple[str, ...]:
    """The turn that moves the stone of ``source`` into ``cell``."""
    return (f"pick_{source}", "close", f"place_{cell}", "open", "home")


def valid_turns_v1() -> tuple[tuple[str, ...], ...]:
    """The language of v1: the 18 turns ``pick_S close place_C open home``.

    Each succeeds from the situations in which source ``S`` holds a stone and cell ``C`` is
    free, and every situation v1 resets to has some such pair; no other sequence succeeds
    without a wasted primitive (one whose removal leaves a sequence that succeeds from the same
    situation). ``tests/envs/tictactoe/test_logic_v1.py`` checks this against a search over the
    primitives' symbolic effects.
    """
    return tuple(turn(source, cell) for source in SOURCES for cell in CELLS)


def tictactoe_v1_outcome(
    robot_stones: Sequence[StoneState],
    other_stones: Sequence[StoneState],
    free_cells: Sequence[str],
    hand_open: bool,
    arm_at_home: bool,
) -> Outcome:
    """Reward and ending of ``TicTacToeTurn-v1`` for one primitive.

    A valid turn (+1, terminated): one of the robot's stones (those at a source at reset) rests
    in a cell that was free at reset, the hand is open and the arm is at home. Failure (0,
    terminated): a stone fell off the table (``stone_off_table``); a robot stone that left its
    source rests outside the board's cells (``stone_outside_board``: on the table, or on top of
    another stone); a stone that was not the robot's to move (on the board, or spare) rests away
    from where it lay at reset (``stone_disturbed``).

    Args:
        robot_stones: the stones at a source at reset; ``at_supply``: still at that source.
        other_stones: every other stone; ``at_supply``: still where it lay at reset (a board
            stone in its cell).
        free_cells: the cells free at reset.
        hand_open: the fingers are open and hold nothing.
        arm_at_home: the hand is at its home position.
    """
    if any(not stone.on_table for stone in (*robot_stones, *other_stones)):
        return Outcome({"turn": 0.0}, terminated=True, reason="stone_off_table")
    if any(s.at_rest and not s.held and not s.at_supply for s in other_stones):
        return Outcome({"turn": 0.0}, terminated=True, reason="stone_disturbed")
    resting = [stone for stone in robot_stones if stone.at_rest and not stone.held]
    if any(stone.cell is None and not stone.at_supply for stone in resting):
        return Outcome({"turn": 0.0}, terminated=True, reason="stone_outside_board")
    placed = any(stone.cell in free_cells for stone in resting)
    if placed and hand_open and arm_at_home:
        return Outcome({"turn": 1.0}, terminated=True, success=True, reason="valid_turn")
    return Outcome({"turn": 0.0})
