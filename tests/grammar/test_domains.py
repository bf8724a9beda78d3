"""Operator domains (grammar.operators): owned by the proposal, reversible, the paper's variant."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.initial import initial_grammar
from grammar.mcmc import TemperatureSchedule
from grammar.operators import OperatorSettings
from grammar.operators.chunk import chunk
from grammar.operators.insert import insert
from grammar.proposal import ProposalDistribution
from grammar.structure import Structure, isomorphism, structure_problem
from grammar.text import parse_grammar


def structure(text: str) -> Structure:
    return Structure.from_grammar(parse_grammar(text))


def test_domains_follow_each_proposals_settings_on_one_structure() -> None:
    """The regression of issue 11: the domains were memoised on the structure under a fixed key,
    so a second proposal with other settings saw the first one's domains."""
    flat = structure("START -> A | B\nA -> a b c\nB -> d e f")
    assert len(ProposalDistribution(min_occurrences=1).domains(flat)["chunk"]) == 4
    assert len(ProposalDistribution(min_occurrences=2).domains(flat)["chunk"]) == 0
    assert len(ProposalDistribution(min_occurrences=1).domains(flat)["chunk"]) == 4
    context = structure("START -> A x | B y\nA -> a b | a c\nB -> c d | c e")
    assert ProposalDistribution().domains(context)["merge"] == (("A", "B"),)
    assert ProposalDistribution(can_follow=set()).domains(context)["merge"] == ()
    assert ProposalDistribution().domains(context)["merge"] == (("A", "B"),)
    assert len(ProposalDistribution(domains="paper").domains(flat)["chunk"]) == 6
    assert len(ProposalDistribution(min_occurrences=2).domains(flat)["chunk"]) == 0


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
        OperatorSettings("greedy")


def test_the_default_domains_insert_a_demonstration_into_start_and_chunk_it_back() -> None:
    """START may hold long productions: the reverse of inserting DEMO1 is chunking START's whole
    production, which the default domains keep although it occurs once."""
    demos = [("a", "b", "c"), ("a", "b", "d"), ("a", "b", "c", "d")]
    start = Structure.from_grammar(initial_grammar(demos))
    proposal = ProposalDistribution(min_occurrences=2)
    # DEMO1's production also occurs inside DEMO3's: chunking it back would chunk both.
    assert proposal.domains(start)["insert"] == ("DEMO2", "DEMO3")
    inserted = insert(start, "DEMO2")
    assert ("a", "b", "d") in proposal.domains(inserted)["chunk"]
    assert chunk(inserted, ("a", "b", "d")).key == start.key
    assert proposal.log_probability("chunk", inserted, start) > -math.inf
    # A nonterminal used once inside a longer production cannot be chunked back: filtered out.
    inner = structure("START -> x A y | z\nA -> p q")
    assert proposal.domains(inner)["insert"] == ()
    assert ProposalDistribution(min_occurrences=1).domains(inner)["insert"] == ("A",)


LIBRARIES = Path(__file__).resolve().parents[2] / "envs"


def _follow(task: str) -> frozenset[tuple[str, str]]:
    from primitives.library import PrimitiveLibrary

    return PrimitiveLibrary.load(LIBRARIES / task / "data" / "library.npz").follow_relation()


def _walk(
    start: Structure, proposal: ProposalDistribution, steps: int, seed: int
) -> tuple[int, int]:
    """Take every valid proposal (a random walk over the grammar space) and check that each one
    has a reverse the proposal can make; returns (valid proposals, operators seen)."""
    rng = np.random.default_rng(seed)
    current, valid, seen = start, 0, set()
    for _ in range(steps):
        move = proposal.sample(current, rng)
        if move.problem is not None:
            continue
        valid += 1
        seen.add(move.operator)
        assert move.log_reverse > -math.inf, (move.description, str(current))
        assert move.log_reverse == proposal.log_probability(
            proposal.operator(move.operator).reverse, move.structure, current
        )
        if move.operator != "split" or all(
            EarleyParser(move.structure.to_grammar()).parse(d).parse_count > 0 for d in DEMOS
        ):
            current = move.structure
    return valid, len(seen)


DEMOS: list[tuple[str, ...]] = []


@pytest.mark.parametrize(
    ("task", "domains"),
    [
        ("tictactoe", "reversible"),
        ("toolbox", "reversible"),
        ("tictactoe", "paper"),
        pytest.param("toolbox", "paper", marks=pytest.mark.slow),
    ],
)
def test_every_move_of_a_long_chain_has_a_reverse(task: str, domains: str) -> None:
    """400 iterations at T = 1 with the shipped library's continuity: no irreversible proposal."""
    from agents.induction import paper_experiment
    from grammar.reproduce import reproduce

    run = reproduce(
        paper_experiment(task),
        seed=5,
        can_follow=_follow(task),
        domains=domains,
        schedule=TemperatureSchedule(1.0, 1.0),
    )
    assert run.result.irreversible == 0
    assert run.result.accepted > 50


@pytest.mark.parametrize("seed", range(6))
def test_every_move_on_random_grammars_has_a_reverse(seed: int) -> None:
    """Random demonstrations over 4 terminals, random continuity relations that hold for them,
    both kinds of domains, with and without the rule "derive alike": a random walk of 150 steps
    that takes every valid move never meets a move without a reverse."""
    rng = np.random.default_rng(seed)
    alphabet = ["a", "b", "c", "d"]
    demos = [
        tuple(str(s) for s in rng.choice(alphabet, size=int(rng.integers(3, 8))))
        for _ in range(int(rng.integers(2, 5)))
    ]
    DEMOS[:] = sorted(set(demos))
    pairs = {(x, y) for x in alphabet for y in alphabet if rng.random() < 0.4}
    pairs |= {(d[i], d[i + 1]) for d in demos for i in range(len(d) - 1)}
    start = Structure.from_grammar(initial_grammar(demos))
    for domains in ("reversible", "paper"):
        for distinct in (True, False):
            proposal = ProposalDistribution(
                can_follow=pairs if seed % 2 else None,
                min_occurrences=2,
                domains=domains,
                distinct=distinct,
            )
            valid, operators = _walk(start, proposal, 150, seed)
            assert valid > 20 and operators >= 3
