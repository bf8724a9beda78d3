"""Shared grammars, random grammars (hypothesis), the brute-force oracle (exhaustive
enumeration of leftmost derivations) and the sampling oracle of the proposal's probabilities.

The oracle knows nothing of Earley: it rewrites the leftmost nonterminal of a sentential form in
every possible way, pruning forms with more symbols than the length bound (no epsilon: every
symbol yields at least one terminal). Each complete leftmost derivation is one parse tree.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import assume
from hypothesis import strategies as st

from grammar.errors import GrammarError
from grammar.model import Grammar, Production
from grammar.proposal import ProposalDistribution
from grammar.structure import Structure
from grammar.text import parse_grammar


@dataclass
class Derivations:
    """The parse trees of one sentence: probabilities and production uses (pre-order)."""

    probs: list[float] = field(default_factory=list)
    uses: list[tuple[int, ...]] = field(default_factory=list)

    @property
    def inside(self) -> float:
        return math.fsum(self.probs)

    @property
    def count(self) -> int:
        return len(self.probs)


def enumerate_derivations(grammar: Grammar, max_length: int) -> dict[tuple[str, ...], Derivations]:
    """Every sentence of length <= max_length with all its leftmost derivations."""
    rules = grammar.rules()
    index = {id(p): i for i, p in enumerate(grammar.productions)}
    out: dict[tuple[str, ...], Derivations] = defaultdict(Derivations)
    stack: list[tuple[tuple[str, ...], float, tuple[int, ...]]] = [((grammar.start,), 1.0, ())]
    while stack:
        form, prob, used = stack.pop()
        position = next((i for i, s in enumerate(form) if s in rules), None)
        if position is None:
            out[form].probs.append(prob)
            out[form].uses.append(used)
            continue
        for production in rules[form[position]]:
            new = form[:position] + production.rhs + form[position + 1 :]
            if len(new) <= max_length:
                stack.append((new, prob * production.prob, (*used, index[id(production)])))
    return dict(out)


def sentence_distribution(grammar: Grammar, max_length: int) -> dict[tuple[str, ...], float]:
    """P(sentence) for every sentence up to ``max_length`` (the whole language if finite)."""
    return {s: d.inside for s, d in enumerate_derivations(grammar, max_length).items()}


def next_oracle(
    sentences: dict[tuple[str, ...], float], prefix: tuple[str, ...], terminals: tuple[str, ...]
) -> dict[str, float]:
    """P(next | prefix) from sentence probabilities (exact when they are the whole language)."""
    n = len(prefix)
    mass = {t: 0.0 for t in terminals}
    end = 0.0
    for sentence, prob in sentences.items():
        if sentence[:n] == prefix:
            if len(sentence) == n:
                end += prob
            else:
                mass[sentence[n]] += prob
    total = math.fsum(mass.values()) + end
    out = {t: m / total for t, m in mass.items()}
    out["<end>"] = end / total
    return out


GRAMMARS = {
    # ambiguous, infinite: the Catalan grammar with a second terminal
    "catalan": """
        S -> S S [0.3] | a [0.5] | b [0.2]
    """,
    # left recursion and unit productions (expression grammar), infinite
    "expression": """
        E -> E plus T [0.3] | T [0.7]
        T -> T times F [0.2] | F [0.8]
        F -> x [0.6] | lp E rp [0.4]
    """,
    # unit chains (S -> A -> B -> C), ambiguity through them, right recursion, infinite
    "units": """
        S -> A [0.5] | A B [0.5]
        A -> B [0.3] | a [0.4] | a A [0.3]
        B -> b [0.6] | C [0.4]
        C -> a b [1.0]
    """,
    # finite and ambiguous
    "finite": """
        S -> A B [0.6] | C [0.4]
        A -> a [0.5] | a a [0.5]
        B -> b [0.5] | a b [0.5]
        C -> a a b [0.7] | A b [0.3]
    """,
    # the paper's tic-tac-toe grammar (finite, unambiguous)
    "tictactoe": """
        START -> MOVE [1.0]
        MOVE  -> pick_near TO [0.4] | pick_far TO [0.6]
        TO    -> LEFT home [0.47] | RIGHT home [0.53]
        LEFT  -> close place_left open [1.0]
        RIGHT -> close place_right open [1.0]
    """,
}

FINITE = ("finite", "tictactoe")


@pytest.fixture(scope="session")
def oracle() -> SimpleNamespace:
    """The enumeration oracle's functions and the shared test grammars (parsed)."""
    return SimpleNamespace(
        derivations=enumerate_derivations,
        sentences=sentence_distribution,
        next=next_oracle,
        grammars={name: parse_grammar(text, name) for name, text in GRAMMARS.items()},
        finite=FINITE,
    )


def grammar_strategy(
    nonterminals: tuple[str, ...], terminals: tuple[str, ...], max_rhs: int, max_weight: int
) -> st.SearchStrategy[Grammar]:
    """Valid grammars over the first 1..len(nonterminals) nonterminals: each has 1 to 4 distinct
    productions of 1 to ``max_rhs`` symbols, with probabilities from integer weights in
    ``0..max_weight`` (0: a probability-0 production)."""

    @st.composite
    def draw_grammar(draw: st.DrawFn) -> Grammar:
        lhss = nonterminals[: draw(st.integers(1, len(nonterminals)))]
        rhs = st.lists(st.sampled_from(lhss + terminals), min_size=1, max_size=max_rhs)
        productions = []
        for lhs in lhss:
            rhss = draw(st.lists(rhs.map(tuple), min_size=1, max_size=4, unique=True))
            weights = [draw(st.integers(0, max_weight)) for _ in rhss]
            assume(sum(weights) > 0)
            productions += [
                Production(lhs, r, w / sum(weights)) for r, w in zip(rhss, weights, strict=True)
            ]
        try:
            return Grammar(tuple(productions))
        except GrammarError:
            assume(False)
            raise

    return draw_grammar()


@pytest.fixture(scope="session")
def random_grammars():  # type: ignore[no-untyped-def]
    """:func:`grammar_strategy`, for tests that draw with ``st.data()``."""
    return grammar_strategy


def check_proposal_frequencies(
    proposal: ProposalDistribution, source: Structure, draws: int, seed: int
) -> Counter[str]:
    """Draw ``draws`` proposals from ``source``: every valid grammar's frequency must lie within
    4.5 binomial standard deviations (+0.002) of the reported total probability
    exp(log_forward), the same for every draw of it. Returns the valid draws per operator."""
    rng = np.random.default_rng(seed)
    seen: Counter[tuple[str, object]] = Counter()
    reported: dict[tuple[str, object], float] = {}
    for _ in range(draws):
        move = proposal.sample(source, rng)
        if move.problem is not None:
            continue
        key = (move.operator, move.structure.key)
        seen[key] += 1
        previous = reported.setdefault(key, move.log_forward)
        assert previous == pytest.approx(move.log_forward)
    for key, count in seen.items():
        expected = math.exp(reported[key])
        tolerance = 4.5 * math.sqrt(expected * (1 - expected) / draws) + 0.002
        assert abs(count / draws - expected) <= tolerance, (key[0], count / draws, expected)
    by_operator: Counter[str] = Counter()
    for (operator, _), count in seen.items():
        by_operator[operator] += count
    return by_operator


@pytest.fixture(scope="session")
def proposal_frequencies() -> Callable[[ProposalDistribution, Structure, int, int], Counter[str]]:
    """:func:`check_proposal_frequencies`, for the tests of the proposal."""
    return check_proposal_frequencies
