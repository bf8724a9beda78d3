"""Reachability, productivity and unit cycles (grammar.rule_graph), and their use in validation."""

from __future__ import annotations

import pytest

from grammar.errors import GrammarError
from grammar.rule_graph import productive, reachable, unit_cycle
from grammar.text import parse_grammar

RULES = {
    "S": [("A", "b"), ("C",)],
    "A": [("a",), ("S", "a")],
    "C": [("D",)],
    "D": [("C",)],
    "E": [("a",)],
}


def test_reachable_is_breadth_first_from_the_start() -> None:
    assert reachable("S", RULES) == ["S", "A", "C", "D"]
    assert reachable("D", RULES) == ["D", "C"]


def test_productive_and_unit_cycle() -> None:
    assert productive(RULES) == {"S", "A", "E"}
    assert unit_cycle(RULES) == ["C", "D", "C"]
    assert unit_cycle({"S": [("S",), ("a",)]}) == ["S", "S"]
    assert unit_cycle({"S": [("A", "A")], "A": [("a",)]}) == []


def test_a_long_unit_chain_validates_without_recursion() -> None:
    # 3,000 unit productions deep: deeper than Python's default recursion limit.
    chain = [f"N{i} -> N{i + 1}" for i in range(3000)]
    grammar = parse_grammar("\n".join(["START -> N0", *chain, "N3000 -> a | N0 b"]))
    assert len(grammar.nonterminals) == 3002
    with pytest.raises(GrammarError, match="unit-production cycle N0 -> N1 -> "):
        parse_grammar("\n".join(["START -> N0", *chain, "N3000 -> a | N0"]))
