"""Operator domains (grammar.domains): owned by the proposal, reversible, the paper's variant."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from grammar.domains import DomainRules
from grammar.errors import GrammarError
from grammar.initial import initial_grammar
from grammar.operators import chunk, insert
from grammar.proposal import ProposalDistribution
from grammar.structure import Structure, isomorphism, structure_problem
from grammar.text import parse_grammar


def structure(text: str) -> Structure:
    return Structure.from_grammar(parse_grammar(text))


def test_domains_follow_each_proposals_settings_on_one_structure() -> None:
    """The regression of issue 11: the domains were memoised on the structure under a fixed key,
    so a second proposal with other settings saw the first one's domains."""
    flat = structure("START -> A | B\nA -> a b c\nB -> d e f")
    assert ProposalDistribution(min_occurrences=1).domains(flat).size("chunk") == 4
    assert ProposalDistribution(min_occurrences=2).domains(flat).size("chunk") == 0
    assert ProposalDistribution(min_occurrences=1).domains(flat).size("chunk") == 4
    context = structure("START -> A x | B y\nA -> a b | a c\nB -> c d | c e")
    assert ProposalDistribution().domains(context).merge == [("A", "B")]
    assert ProposalDistribution(can_follow=set()).domains(context).merge == []
    assert ProposalDistribution().domains(context).merge == [("A", "B")]
    assert ProposalDistribution(domains="paper").domains(flat).size("chunk") == 6
    assert ProposalDistribution(min_occurrences=2).domains(flat).size("chunk") == 0


def test_canonical_keys_are_the_same_in_another_process() -> None:
    text = "START -> A c | B\\nA -> x y\\nB -> y x A"
    code = (
        "from grammar.structure import Structure\n"
        "from grammar.text import parse_grammar\n"
        "Structure.from_grammar(parse_grammar('START -> q | w | x | y')).key\n"
        f"print(repr(Structure.from_grammar(parse_grammar('{text}')).key))\n"
    )
    other = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert other == repr(structure(text.replace("\\n", "\n")).key)


def test_structures_that_derive_alike_have_exact_keys_and_an_option() -> None:
    first = structure("START -> A c | B d | C\nA -> x y\nB -> x y\nC -> A B")
    second = structure("START -> Q c | P d | R\nQ -> x y\nP -> x y\nR -> Q P")
    swapped = structure("START -> Q c | P d | R\nQ -> x y\nP -> x y\nR -> P Q")
    assert not first.is_discrete
    assert first.key == second.key != swapped.key
    renaming = isomorphism(first, second)
    assert renaming == {"START": "START", "A": "Q", "B": "P", "C": "R"}
    assert "alike" in str(structure_problem(first))
    assert structure_problem(first, distinct=False) is None


def test_unknown_domains_raise() -> None:
    with pytest.raises(GrammarError, match="unknown domains"):
        DomainRules("greedy")


def test_the_default_domains_insert_a_demonstration_into_start_and_chunk_it_back() -> None:
    """START may hold long productions: the reverse of inserting DEMO1 is chunking START's whole
    production, which the default domains keep although it occurs once."""
    demos = [("a", "b", "c"), ("a", "b", "d"), ("a", "b", "c", "d")]
    start = Structure.from_grammar(initial_grammar(demos))
    proposal = ProposalDistribution(min_occurrences=2)
    # DEMO1's production also occurs inside DEMO3's: chunking it back would chunk both.
    assert proposal.domains(start).insert == ["DEMO2", "DEMO3"]
    inserted = insert(start, "DEMO2")
    assert ("a", "b", "d") in proposal.domains(inserted).chunk_set
    assert chunk(inserted, ("a", "b", "d")).key == start.key
    assert proposal.log_probability("chunk", inserted, start) > -math.inf
    # A nonterminal used once inside a longer production cannot be chunked back: filtered out.
    inner = structure("START -> x A y | z\nA -> p q")
    assert proposal.domains(inner).insert == []
    assert ProposalDistribution(min_occurrences=1).domains(inner).insert == ["A"]
