"""Symbolic task logic (``envs.logic`` and the tasks' ``logic`` modules): valid toolbox orders,
tic-tac-toe outcomes, feasibility masks."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from envs.logic import HandState, feasible_mask
from envs.tictactoe.logic import PRIMITIVES as TICTACTOE_PRIMITIVES
from envs.tictactoe.logic import StoneState, tictactoe_outcome
from envs.toolbox.logic import ITEMS as TOOLBOX_ITEMS
from envs.toolbox.logic import PRIMITIVES as TOOLBOX_PRIMITIVES
from envs.toolbox.logic import VALID_ORDERS as TOOLBOX_VALID_ORDERS
from envs.toolbox.logic import is_valid_prefix, toolbox_outcome
from grammar.demos import read_demos

ENVS = Path(__file__).resolve().parents[2] / "envs"
B, S = "board", "screw"


def test_valid_orders_are_the_papers_three_by_brute_force() -> None:
    complete = [
        seq for seq in itertools.product((B, S), repeat=TOOLBOX_ITEMS) if is_valid_prefix(seq)
    ]
    letters = sorted("".join(kind[0].upper() for kind in seq) for seq in complete)
    assert letters == ["BBSBSBSS", "BSBSBSBS", "SBSBSBSB"]
    # Prefix-closed: every prefix of a valid sequence is valid, the empty one included.
    for seq in complete:
        assert all(is_valid_prefix(seq[:n]) for n in range(TOOLBOX_ITEMS + 1))


@pytest.mark.parametrize("order", TOOLBOX_VALID_ORDERS)
def test_valid_order_earns_one_eighth_per_item_and_succeeds(order: tuple[str, ...]) -> None:
    total = 0.0
    for n in range(1, TOOLBOX_ITEMS + 1):
        outcome = toolbox_outcome(order[: n - 1], order[:n])
        assert outcome.reward == pytest.approx(1 / 8)
        assert outcome.terminated == (n == TOOLBOX_ITEMS)
        assert outcome.success == (n == TOOLBOX_ITEMS)
        total += outcome.reward
    assert total == pytest.approx(1.0)


@pytest.mark.parametrize(
    "handed",
    [(S, S), (B, B, B), (B, S, S), (S, B, B), (B, B, S, S), (B, S, B, S, B, S, S)],
)
def test_wrong_order_terminates_without_reward_for_the_breaking_item(
    handed: tuple[str, ...],
) -> None:
    outcome = toolbox_outcome(handed[:-1], handed)
    assert outcome.terminated and not outcome.success
    assert outcome.reward == 0.0
    assert outcome.reason == "wrong_order"


def test_two_items_in_one_primitive_earn_until_the_order_breaks() -> None:
    outcome = toolbox_outcome((), (B, S, S))
    assert outcome.reward == pytest.approx(2 / 8)
    assert outcome.terminated and not outcome.success


def test_no_item_is_no_reward_and_a_lost_item_terminates() -> None:
    assert toolbox_outcome((B,), (B,)) == toolbox_outcome((B,), (B,), item_lost=False)
    assert toolbox_outcome((B,), (B,)).reward == 0.0
    assert not toolbox_outcome((B,), (B,)).terminated
    lost = toolbox_outcome((B,), (B,), item_lost=True)
    assert lost.terminated and not lost.success and lost.reason == "item_off_table"
    with pytest.raises(ValueError, match="taken back"):
        toolbox_outcome((B, S), (B,))


def test_tictactoe_outcomes() -> None:
    supply = StoneState(cell=None, at_supply=True)
    placed = StoneState(cell="left")
    free = ("left", "right")
    valid = tictactoe_outcome([placed, supply], free, hand_open=True, arm_at_home=True)
    assert valid.success and valid.terminated and valid.reward == 1.0
    # Hand still closed, or arm not yet home: the turn is not complete.
    for hand_open, at_home in [(False, True), (True, False)]:
        outcome = tictactoe_outcome([placed, supply], free, hand_open, at_home)
        assert not outcome.terminated and outcome.reward == 0.0
    # Held or still moving stones in a cell do not count.
    for stone in [StoneState(cell="left", held=True), StoneState(cell="left", at_rest=False)]:
        assert not tictactoe_outcome([stone, supply], free, True, True).success
    # A target cell occupied at reset is not free.
    assert not tictactoe_outcome([placed, supply], ("right",), True, True).success
    # A non-target cell lets the episode go on.
    assert not tictactoe_outcome([StoneState(cell="center"), supply], free, True, True).terminated


@pytest.mark.parametrize(
    ("stone", "reason"),
    [
        (StoneState(cell=None, on_table=False), "stone_off_table"),
        (StoneState(cell=None), "stone_outside_board"),
    ],
)
def test_tictactoe_failures_terminate_with_zero(stone: StoneState, reason: str) -> None:
    placed = StoneState(cell="left")
    outcome = tictactoe_outcome([placed, stone], ("left", "right"), True, True)
    assert outcome.terminated and not outcome.success
    assert outcome.reward == 0.0 and outcome.reason == reason


def _ideal_hand(demo: tuple[str, ...]) -> list[HandState]:
    """The hand state before each primitive if every primitive does what its name says."""
    closed = holding = at_object = False
    states = []
    for name in demo:
        states.append(HandState(gripper_closed=closed, holding=holding))
        if name.startswith(("pick_", "take_")):
            at_object = True
        elif name.startswith("close"):
            closed, holding = True, at_object
        elif name.startswith("open"):
            closed = holding = at_object = False
        elif name == "home":
            at_object = False
    return states


@pytest.mark.parametrize(
    ("demos", "names"),
    [("tictactoe.demos", TICTACTOE_PRIMITIVES), ("toolbox.demos", TOOLBOX_PRIMITIVES)],
)
def test_every_demonstrated_primitive_is_feasible(demos: str, names: tuple[str, ...]) -> None:
    for demo in read_demos(ENVS / demos.removesuffix(".demos") / "data" / demos):
        for name, hand in zip(demo, _ideal_hand(demo), strict=True):
            assert feasible_mask(names, hand)[names.index(name)], (demo, name)


def test_feasibility_rules() -> None:
    names = TICTACTOE_PRIMITIVES
    empty_open = dict(zip(names, feasible_mask(names, HandState(False, False)), strict=True))
    assert empty_open == {
        "pick_near": True,
        "pick_far": True,
        "place_left": False,
        "place_right": False,
        "home": True,
        "close": True,
        "open": False,
    }
    holding = dict(zip(names, feasible_mask(names, HandState(True, True)), strict=True))
    assert holding == {
        "pick_near": False,
        "pick_far": False,
        "place_left": True,
        "place_right": True,
        "home": True,
        "close": False,
        "open": True,
    }
    closed_empty = feasible_mask(names, HandState(True, False))
    assert closed_empty.tolist() == [False, False, False, False, True, False, True]
    empty_supply = feasible_mask(names, HandState(False, False), {"pick_near": False})
    assert not empty_supply[names.index("pick_near")] and empty_supply[names.index("pick_far")]
    with pytest.raises(ValueError, match="wave"):
        feasible_mask(("wave",), HandState(False, False))
