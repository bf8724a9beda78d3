"""Symbolic task logic of the primitive-level tasks: valid orders, outcomes, feasibility masks.

Pure Python/numpy, no MuJoCo: the environments (``envs/tictactoe_turn.py``,
``envs/toolbox_assembly.py``) reduce the physical state after each primitive to the small facts
below (what is held, where each stone rests, which items the person has taken) and ask these
functions what the task makes of them. Success is defined by the task, never by a grammar.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

TICTACTOE_PRIMITIVES: tuple[str, ...] = (
    "pick_near",
    "pick_far",
    "place_left",
    "place_right",
    "home",
    "close",
    "open",
)
"""The action order of ``MPGrammar/TicTacToeTurn-v0``: action ``i`` executes ``names[i]``."""

TOOLBOX_PRIMITIVES: tuple[str, ...] = (
    "take_board",
    "take_screw",
    "give_board",
    "give_screw",
    "home",
    "close_board",
    "open_board",
    "close_screw",
    "open_screw",
)
"""The action order of ``MPGrammar/ToolboxAssembly-v0``: action ``i`` executes ``names[i]``."""

TOOLBOX_KINDS: tuple[str, ...] = ("board", "screw")
"""The kinds of toolbox items, in the order the observation's per-kind entries use."""

TOOLBOX_VALID_ORDERS: tuple[tuple[str, ...], ...] = tuple(
    tuple("board" if letter == "B" else "screw" for letter in order)
    for order in ("BSBSBSBS", "SBSBSBSB", "BBSBSBSS")
)
"""The three demonstrated hand-over orders (paper Section V-B), any of which is a valid assembly."""

TOOLBOX_ITEMS = 8
"""Items handed over in a complete assembly: four boards and four screws."""

TICTACTOE_TARGETS: tuple[str, ...] = ("left", "right")
"""The board's target cells of a turn."""


@dataclass(frozen=True, slots=True)
class Outcome:
    """What the task makes of the state after one primitive.

    Attributes:
        reward_terms: named reward contributions; the step's reward is their sum.
        terminated: the episode ended in a terminal state of the task (success or failure).
        success: the task was achieved.
        reason: why the episode terminated (``""`` while it goes on), e.g. ``"stone_off_table"``.
    """

    reward_terms: Mapping[str, float] = field(default_factory=dict)
    terminated: bool = False
    success: bool = False
    reason: str = ""

    @property
    def reward(self) -> float:
        """The step's reward: the sum of the reward terms."""
        return float(sum(self.reward_terms.values()))


# --- toolbox ---------------------------------------------------------------------------------


def is_valid_prefix(handed: Sequence[str]) -> bool:
    """Is the sequence of handed item kinds a prefix of one of the valid orders?

    Args:
        handed: kinds (``"board"``/``"screw"``) in the order the person took them.
    """
    n = len(handed)
    return any(tuple(handed) == order[:n] for order in TOOLBOX_VALID_ORDERS)


def toolbox_outcome(
    handed_before: Sequence[str], handed_after: Sequence[str], item_lost: bool = False
) -> Outcome:
    """Reward and ending of ``ToolboxAssembly`` for one primitive.

    Each item that reaches the person earns ``1/8`` while the handed sequence is still a prefix
    of a valid order; the first item that breaks every valid order earns nothing and terminates
    the episode. All eight handed in a valid order is success. An item that fell off the table
    (``item_lost``) makes a complete assembly impossible and terminates the episode with 0.

    Args:
        handed_before: kinds handed over before the primitive.
        handed_after: kinds handed over after it (``handed_before`` extended).
        item_lost: an item left the table (fell to the floor).
    """
    if tuple(handed_after[: len(handed_before)]) != tuple(handed_before):
        raise ValueError("envs/tasks.py: toolbox_outcome: handed items cannot be taken back")
    handover = 0.0
    for n in range(len(handed_before) + 1, len(handed_after) + 1):
        if not is_valid_prefix(handed_after[:n]):
            return Outcome({"handover": handover}, terminated=True, reason="wrong_order")
        handover += 1.0 / TOOLBOX_ITEMS
    if len(handed_after) == TOOLBOX_ITEMS:
        return Outcome({"handover": handover}, terminated=True, success=True, reason="assembled")
    if item_lost:
        return Outcome({"handover": handover}, terminated=True, reason="item_off_table")
    return Outcome({"handover": handover})


# --- tic-tac-toe -----------------------------------------------------------------------------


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


# --- feasibility -----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class HandState:
    """The physical state of the hand that decides which primitives are feasible.

    Attributes:
        gripper_closed: the gripper's command is closed (the last hand primitive was a close).
        holding: the gripper holds an object (both fingers touch it).
    """

    gripper_closed: bool
    holding: bool


def feasible_mask(
    names: Sequence[str], hand: HandState, supply: Mapping[str, bool] | None = None
) -> NDArray[np.bool_]:
    """Which primitives are physically feasible now (MaskablePPO's ``action_masks``).

    Feasibility only, no knowledge of the task's order:

    - ``pick_*`` / ``take_*``: the gripper is open, holds nothing, and its supply has an object
      (``supply[name]``; a missing entry counts as stocked);
    - ``place_*`` / ``give_*``: the gripper holds an object;
    - ``close*``: the gripper is open and holds nothing (no close while holding);
    - ``open*``: the gripper is closed;
    - ``home``: always.

    Args:
        names: the primitive names in action order.
        hand: the hand's state.
        supply: for each ``pick_*``/``take_*`` name, whether its supply still has an object.

    Returns:
        (len(names),) bool mask, True where the primitive is feasible.

    Raises:
        ValueError: a name none of the rules knows.
    """
    supply = supply or {}
    empty_open = not hand.gripper_closed and not hand.holding
    mask = np.zeros(len(names), dtype=bool)
    for index, name in enumerate(names):
        if name.startswith(("pick_", "take_")):
            mask[index] = empty_open and supply.get(name, True)
        elif name.startswith(("place_", "give_")):
            mask[index] = hand.holding
        elif name.startswith("close"):
            mask[index] = empty_open
        elif name.startswith("open"):
            mask[index] = hand.gripper_closed
        elif name == "home":
            mask[index] = True
        else:
            raise ValueError(f"envs/tasks.py: feasible_mask: no feasibility rule for {name!r}")
    return mask
