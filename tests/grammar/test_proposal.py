"""The proposal reports the true total probability of every grammar it proposes."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from grammar.errors import GrammarError
from grammar.operators import PAPER_OPERATORS
from grammar.proposal import ProposalDistribution, parse_operator_weights
from grammar.structure import Structure, structure_problem
from grammar.text import parse_grammar

SMALL = """
START -> A B | A C | B A
A -> x y | x z | A w
B -> y z w x
C -> w x y
"""

SYMMETRIC = """
START -> D1 | D2 | D3
D1 -> a b c
D2 -> a b d
D3 -> a b c d
"""


def structure(text: str) -> Structure:
    return Structure.from_grammar(parse_grammar(text))


@pytest.mark.parametrize(
    ("text", "duplicate", "min_occurrences", "domains"),
    [
        (SMALL, 0.25, 1, "reversible"),
        (SMALL, 0.0, 2, "reversible"),
        (SYMMETRIC, 0.25, 1, "reversible"),
        (SMALL, 0.25, 2, "paper"),
        (SYMMETRIC, 0.25, 2, "paper"),
    ],
)
def test_reported_probability_matches_sampling_frequency(
    text: str, duplicate: float, min_occurrences: int, domains: str, proposal_frequencies: Any
) -> None:
    """Seed 0, 15,000 proposals: every valid grammar's frequency lies within 4.5 binomial
    standard deviations (+0.002) of the reported total probability exp(log_forward)."""
    proposal = ProposalDistribution(
        duplicate_probability=duplicate, min_occurrences=min_occurrences, domains=domains
    )
    counts = proposal_frequencies(proposal, structure(text), 15_000, 0)
    assert len(counts) >= 2 and sum(counts.values()) > 5_000


@pytest.mark.parametrize("text", [SMALL, SYMMETRIC])
def test_valid_proposals_have_positive_forward_probability(text: str) -> None:
    source = structure(text)
    proposal = ProposalDistribution()
    rng = np.random.default_rng(1)
    for _ in range(500):
        move = proposal.sample(source, rng)
        if move.problem is None:
            assert math.isfinite(move.log_forward)
            assert structure_problem(move.structure) is None
            reverse = proposal.operator(move.operator).reverse
            back = proposal.log_probability(reverse, move.structure, source)
            assert back == move.log_reverse


def test_operator_mixture_is_eq_10() -> None:
    source = structure("START -> a b c")
    probabilities = ProposalDistribution({"chunk": 2.0}).operator_probabilities(source)
    # Only chunk has a non-empty domain (no nonterminal besides START).
    assert probabilities == {"merge": 0.0, "split": 0.0, "chunk": 1.0, "insert": 0.0}
    # Chunk ("c d", "A c") and split (A) apply; merge needs two nonterminals, insert one with
    # a single production.
    source = structure("START -> A c d | A d\nA -> a b | b a")
    probabilities = ProposalDistribution({"chunk": 2.0}).operator_probabilities(source)
    assert probabilities["chunk"] == pytest.approx(2 / 3)
    assert probabilities["split"] == pytest.approx(1 / 3)
    assert probabilities["merge"] == probabilities["insert"] == 0.0


def test_parse_operator_weights() -> None:
    assert parse_operator_weights("chunk=2,insert=2") == {
        "merge": 1.0,
        "split": 1.0,
        "chunk": 2.0,
        "insert": 2.0,
    }
    assert [op.name for op in PAPER_OPERATORS] == list(parse_operator_weights(""))


def test_without_any_applicable_operator_the_proposal_is_a_rejection() -> None:
    # Nothing to merge or split, to chunk (the whole production of a single-production rule) or
    # to insert (START); also the initial grammar of "a b" once D1 may not be inserted (used once).
    for text, min_occurrences in [("START -> a b", 1), ("START -> D1\nD1 -> a b", 2)]:
        source = structure(text)
        proposal = ProposalDistribution(min_occurrences=min_occurrences)
        move = proposal.sample(source, np.random.default_rng(0))
        assert move.operator == "none" and move.problem is not None
        assert move.structure == source and move.log_forward == -math.inf


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        ({"merge": 0, "split": 0, "chunk": 0, "insert": 0}, "every operator weight is 0"),
        ({"merge": -1}, "weight of merge must be >= 0"),
        ({"chunk": math.inf}, "weight of chunk must be >= 0"),
    ],
)
def test_bad_operator_weights_raise(weights: dict[str, float], message: str) -> None:
    with pytest.raises(GrammarError, match=message):
        ProposalDistribution(weights)
