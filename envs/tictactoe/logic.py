"""Symbolic logic of the tic-tac-toe turn: the primitives, the demonstrated turns, the outcome.

Pure Python, no MuJoCo: ``envs.tictactoe.env`` reduces the physical state after each primitive
to :class:`StoneState` facts and asks :func:`tictactoe_outcome` what they mean.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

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
