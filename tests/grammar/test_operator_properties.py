"""Property tests (hypothesis): random demonstrations, random walks of proposals."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar.earley import EarleyParser
from grammar.initial import initial_grammar
from grammar.operators.insert import insert
from grammar.proposal import ProposalDistribution
from grammar.structure import Structure, structure_problem

DEMOS = st.lists(
    st.lists(st.sampled_from(["a", "b", "c"]), min_size=1, max_size=6).map(tuple),
    min_size=1,
    max_size=4,
)


@settings(max_examples=40, deadline=None)
@given(demos=DEMOS, seed=st.integers(0, 2**16), min_occurrences=st.sampled_from([1, 2]))
def test_random_walks_keep_every_invariant(
    demos: list[tuple[str, ...]], seed: int, min_occurrences: int
) -> None:
    current = Structure.from_grammar(initial_grammar(demos))
    proposal = ProposalDistribution(min_occurrences=min_occurrences)
    rng = np.random.default_rng(seed)
    for _ in range(12):
        if sum(proposal.operator_probabilities(current).values()) == 0:
            break
        move = proposal.sample(current, rng)
        if move.problem is not None:
            continue
        assert structure_problem(move.structure) is None
        grammar = move.structure.to_grammar()
        assert grammar.start == "START"
        parser = EarleyParser(grammar)
        parses = all(parser.parse(d).parse_count > 0 for d in set(demos))
        if move.operator != "split":
            assert parses, move.description
        assert move.log_forward == proposal.log_probability(move.operator, current, move.structure)
        assert math.isfinite(move.log_forward)
        if move.operator == "chunk":
            (new,) = [n for n in move.structure.rules if n not in current.rules]
            assert insert(move.structure, new) == current
            assert move.log_reverse > -math.inf
        if move.operator == "merge" and len(move.structure.pairs()) == len(current.pairs()):
            assert move.log_reverse > -math.inf  # no collapse: the paper's split undoes it
        if parses:
            current = move.structure
