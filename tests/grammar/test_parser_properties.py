"""Property tests (hypothesis) on random small grammars: parser, prefixes, finite languages."""

from __future__ import annotations

import contextlib
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.model import Grammar, Production
from grammar.sampling import sample

NONTERMINALS = ("S", "A", "B")
TERMINALS = ("a", "b", "c")
SETTINGS = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)


@st.composite
def grammars(draw: st.DrawFn) -> Grammar:
    n_nt = draw(st.integers(1, 3))
    nonterminals = NONTERMINALS[:n_nt]
    symbols = st.sampled_from(nonterminals + TERMINALS)
    productions = []
    for lhs in nonterminals:
        rhss = draw(
            st.lists(
                st.lists(symbols, min_size=1, max_size=3).map(tuple),
                min_size=1,
                max_size=3,
                unique=True,
            )
        )
        weights = draw(st.lists(st.integers(1, 5), min_size=len(rhss), max_size=len(rhss)))
        total = sum(weights)
        productions += [
            Production(lhs, rhs, w / total) for rhs, w in zip(rhss, weights, strict=True)
        ]
    try:
        grammar = Grammar(tuple(productions))
    except GrammarError:
        assume(False)
        raise
    return grammar


def finite_max_length(grammar: Grammar) -> int | None:
    """The longest sentence's length if the language is finite (no recursion), else None."""
    rules = grammar.rules()
    memo: dict[str, int] = {}
    visiting: set[str] = set()

    def longest(symbol: str) -> int | None:
        if symbol not in rules:
            return 1
        if symbol in visiting:
            return None
        if symbol not in memo:
            visiting.add(symbol)
            best = 0
            for production in rules[symbol]:
                parts = [longest(s) for s in production.rhs]
                if any(p is None for p in parts):
                    visiting.discard(symbol)
                    return None
                best = max(best, sum(p for p in parts if p is not None))
            visiting.discard(symbol)
            memo[symbol] = best
        return memo[symbol]

    return longest(grammar.start)


def samples(grammar: Grammar, seed: int, n: int = 8) -> list[tuple[str, ...]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        with contextlib.suppress(GrammarError):
            out.append(sample(grammar, rng, max_length=25))
    return out


@SETTINGS
@given(grammar=grammars(), seed=st.integers(0, 2**16))
def test_sampled_sentences_parse_with_positive_probability(oracle, grammar, seed):
    parser = EarleyParser(grammar)
    sentences = samples(grammar, seed)
    truth = oracle.derivations(grammar, 5)
    for sentence in sentences:
        forest = parser.parse(sentence)
        assert forest.parse_count >= 1
        assert -math.inf < forest.log_inside <= 1e-12
        log_best, tree = forest.viterbi()
        assert tree.leaves() == sentence
        assert log_best <= forest.log_inside + 1e-12
        assert forest.log_average <= log_best + 1e-12
        if len(sentence) <= 5:
            assert forest.parse_count == truth[sentence].count
            assert forest.log_inside == pytest.approx(math.log(truth[sentence].inside), abs=1e-9)


@pytest.mark.filterwarnings("ignore::grammar.consistency.InconsistentGrammarWarning")
@SETTINGS
@given(grammar=grammars(), seed=st.integers(0, 2**16))
def test_next_distributions_sum_to_one_along_sampled_sentences(grammar, seed):
    parser = EarleyParser(grammar)
    for sentence in samples(grammar, seed, 4):
        state = parser.prefix_state()
        for position in range(len(sentence) + 1):
            distribution = state.next_distribution()
            assert math.fsum(distribution.values()) == pytest.approx(1.0, abs=1e-12)
            assert all(p >= 0.0 for p in distribution.values())
            if position == len(sentence):
                assert distribution["<end>"] > 0.0
            else:
                assert distribution[sentence[position]] > 0.0
                state = state.extend(sentence[position])


@SETTINGS
@given(grammar=grammars())
def test_finite_languages_sum_to_one_and_match_enumeration(oracle, grammar):
    longest = finite_max_length(grammar)
    assume(longest is not None and longest <= 9)
    assert longest is not None
    sentences = oracle.sentences(grammar, longest)
    parser = EarleyParser(grammar)
    inside = [math.exp(parser.parse(s).log_inside) for s in sentences]
    assert math.fsum(inside) == pytest.approx(1.0, abs=1e-9)
    prefixes = sorted({s[:k] for s in sentences for k in range(len(s))}, key=len)[:25]
    for prefix in prefixes:
        expected = oracle.next(sentences, prefix, grammar.terminals)
        got = parser.next_distribution(prefix)
        for key, value in expected.items():
            assert got[key] == pytest.approx(value, abs=1e-9)
