"""The v1 assembly rule and its language, against a brute-force enumeration."""

import itertools

import pytest

from envs.toolbox.logic import HANDOVER
from envs.toolbox.logic import VALID_ORDERS as V0_ORDERS
from envs.toolbox.logic_v1 import (
    VALID_ORDERS,
    is_valid_prefix,
    toolbox_v1_outcome,
    valid_sequences,
)


def _rule_holds(order: tuple[str, ...]) -> bool:
    """The rule read literally: the i-th screw needs at least i boards before it."""
    for i, kind in enumerate(order):
        if kind == "screw":
            screw_rank = order[: i + 1].count("screw")
            if order[:i].count("board") < screw_rank:
                return False
    return True


def _brute_force_orders() -> set[tuple[str, ...]]:
    words = set(itertools.permutations(["board"] * 4 + ["screw"] * 4))
    return {w for w in words if _rule_holds(w)}


def test_valid_orders_are_the_brute_force_enumeration_of_the_rule():
    assert set(VALID_ORDERS) == _brute_force_orders()
    assert len(VALID_ORDERS) == len(set(VALID_ORDERS)) == 14  # Catalan(4)


def test_language_is_the_orders_with_the_demonstrated_handover():
    expected = {
        tuple(p for kind in order for p in HANDOVER[kind]) for order in _brute_force_orders()
    }
    language = valid_sequences()
    assert set(language) == expected and len(language) == 14
    assert all(len(sequence) == 40 for sequence in language)


def test_two_paper_orders_are_valid_and_screw_first_is_not():
    bsbs, sbsb, bbsb = V0_ORDERS
    assert bsbs in VALID_ORDERS and bbsb in VALID_ORDERS and sbsb not in VALID_ORDERS


@pytest.mark.parametrize("length", range(9))
def test_valid_prefix_iff_some_valid_order_extends_it(length):
    orders = _brute_force_orders()
    for word in itertools.product(["board", "screw"], repeat=length):
        extendable = any(order[:length] == word for order in orders)
        assert is_valid_prefix(word) == extendable, word


def test_outcome_rewards_and_ends():
    order = VALID_ORDERS[3]
    handed: tuple[str, ...] = ()
    total = 0.0
    for i, kind in enumerate(order):
        outcome = toolbox_v1_outcome(handed, (*handed, kind))
        handed = (*handed, kind)
        total += outcome.reward
        assert outcome.terminated == (i == 7) and outcome.success == (i == 7)
    assert total == pytest.approx(1.0)
    wrong = toolbox_v1_outcome(("board", "screw"), ("board", "screw", "screw"))
    assert wrong.terminated and not wrong.success and wrong.reason == "wrong_order"
    assert wrong.reward == 0.0
    lost = toolbox_v1_outcome(("board",), ("board",), item_lost=True)
    assert lost.terminated and lost.reason == "item_off_table"
    with pytest.raises(ValueError):
        toolbox_v1_outcome(("board",), ("screw",))
