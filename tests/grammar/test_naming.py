"""Readable, unique, stable nonterminal names."""

from __future__ import annotations

import pytest

from grammar.errors import GrammarError
from grammar.naming import name_nonterminals
from grammar.structure import Structure
from grammar.text import parse_grammar

FIG4B = """
START -> MOVE
MOVE  -> pick_near TO [0.4] | pick_far TO [0.6]
TO    -> LEFT home | RIGHT home
LEFT  -> close place_left open
RIGHT -> close place_right open
"""
RENAMED = """
START -> N7
N7 -> pick_far N2 [0.6] | pick_near N2 [0.4]
N2 -> N9 home | N1 home
N9 -> close place_right open
N1 -> close place_left open
"""


def test_readable_names_come_from_the_primitives() -> None:
    named = name_nonterminals(parse_grammar(FIG4B))
    assert set(named.nonterminals) == {
        "START",
        "PICK_FAR_OR_NEAR",
        "CLOSE_LEFT_OR_RIGHT",
        "CLOSE_PLACE_LEFT_OPEN",
        "CLOSE_PLACE_RIGHT_OPEN",
    }
    assert Structure.from_grammar(named) == Structure.from_grammar(parse_grammar(FIG4B))


def test_names_are_stable_under_renaming_and_unique() -> None:
    first = name_nonterminals(parse_grammar(FIG4B))
    second = name_nonterminals(parse_grammar(RENAMED))
    assert first == second
    clash = parse_grammar("START -> A | B\nA -> x y z | x\nB -> x y z w | x")
    names = name_nonterminals(clash).nonterminals
    assert len(set(names)) == len(names) == 3


def test_index_names() -> None:
    named = name_nonterminals(parse_grammar(FIG4B), "index")
    assert named.nonterminals == ("START", "N1", "N2", "N3", "N4")
    assert named.productions_of("N1")[0].rhs == ("pick_near", "N2")
    with pytest.raises(GrammarError):
        name_nonterminals(parse_grammar(FIG4B), "fancy")
