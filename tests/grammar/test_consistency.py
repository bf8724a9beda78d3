"""Termination probabilities and inconsistent grammars (grammar.consistency), against closed
forms, Kleene iteration and the enumeration oracle; ``next`` and sampling conditioned on
termination."""

from __future__ import annotations

import math
import warnings
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from grammar import consistency
from grammar.consistency import (
    InconsistentGrammarWarning,
    conditioned_on_termination,
    termination_probabilities,
)
from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.model import Grammar, Production
from grammar.prefix import END
from grammar.sampling import sample_many
from grammar.text import parse_grammar

SETTINGS = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def catalan(p: float) -> Grammar:
    return Grammar((Production("S", ("S", "S"), p), Production("S", ("a",), 1.0 - p)))


def catalan_sentence(p: float, n: int) -> float:
    """P(a^n) under S -> S S [p] | a [1 - p]: Catalan(n - 1) trees of p^(n-1) (1-p)^n."""
    trees = math.comb(2 * (n - 1), n - 1) // n
    return trees * p ** (n - 1) * (1.0 - p) ** n


@pytest.mark.parametrize("p", [0.0, 0.1, 0.3, 0.45, 0.5, 0.501, 0.55, 0.6, 0.75, 0.9, 0.99, 1.0])
def test_binary_catalan_terminates_with_min_one_and_the_odds(p):
    """q = p q^2 + 1 - p has the roots 1 and (1 - p) / p; the least one in [0, 1] is q."""
    grammar = catalan(p)
    q = termination_probabilities(grammar)["S"]
    expected = min(1.0, (1.0 - p) / p) if p > 0 else 1.0
    assert q == pytest.approx(expected, abs=1e-12)
    assert (q == 1.0) == (p <= 0.5)  # consistent: derivations terminate with probability 1
    if p <= 0.5:
        assert q == 1.0  # exactly, also at the critical p = 0.5 (a double root)


@pytest.mark.parametrize("p", [0.2, 1 / 3, 0.5, 0.8])
def test_ternary_and_mutual_recursion_closed_forms(p):
    # S -> S S S [p] | a [1-p]: q = 1 or the positive root of p q^2 + p q - (1 - p).
    ternary = Grammar((Production("S", ("S", "S", "S"), p), Production("S", ("a",), 1 - p)))
    root = (-p + math.sqrt(p * p + 4 * p * (1 - p))) / (2 * p)
    expected = min(1.0, root)
    assert termination_probabilities(ternary)["S"] == pytest.approx(expected, abs=1e-12)
    # S -> A A [p] | a, A -> S [1]: through a unit production, the same as the binary case.
    mutual = parse_grammar(f"S -> A A [{p!r}] | a [{1 - p!r}]\nA -> S b [1.0]")
    q = termination_probabilities(mutual)
    assert q["S"] == pytest.approx(min(1.0, (1 - p) / p), abs=1e-12)
    assert q["A"] == q["S"]


def kleene(grammar: Grammar, steps: int) -> list[dict[str, float]]:
    """q_{k+1} = f(q_k) from 0, every step: rises to the least fixed point (geometrically, or
    like 1/k when the grammar is critical)."""
    rules = grammar.rules()
    q = dict.fromkeys(rules, 0.0)
    out = []
    for _ in range(steps):
        q = {
            lhs: math.fsum(p.prob * math.prod(q.get(s, 1.0) for s in p.rhs) for p in prods)
            for lhs, prods in rules.items()
        }
        out.append(q)
    return out


def recursive_grammars(random_grammars):  # type: ignore[no-untyped-def]
    """Up to three nonterminals, one terminal, productions of up to four symbols: recursion,
    critical and inconsistent grammars are common."""
    return random_grammars(("S", "A", "B"), ("a",), 4, 6)


@SETTINGS
@given(data=st.data())
def test_termination_is_the_least_fixed_point(random_grammars, data):
    grammar = data.draw(recursive_grammars(random_grammars))
    q = termination_probabilities(grammar)
    iterates = kleene(grammar, 4000)
    half, full = iterates[1999], iterates[3999]
    for lhs, prods in grammar.rules().items():
        value = math.fsum(p.prob * math.prod(q.get(s, 1.0) for s in p.rhs) for p in prods)
        assert value == pytest.approx(q[lhs], abs=1e-6)  # a fixed point (1e-6: see TOLERANCE)
        # The least one: above every Kleene iterate, and no further above the last than the
        # error a 1/k convergence still has, plus TOLERANCE. For e_k ~ c/k the error left at
        # step 4,000 equals the last 2,000 steps' gain; near-critical grammars reach that
        # regime late (Hypothesis found one still 2.5 gains short at 4,000), so allow 10 gains.
        # A geometric convergence gains ~0, so there the bound is TOLERANCE.
        gain = full[lhs] - half[lhs]
        assert full[lhs] - 1e-12 <= q[lhs] <= full[lhs] + 10 * gain + 1e-6
        assert 0.0 <= q[lhs] <= 1.0


@SETTINGS
@given(data=st.data())
def test_the_conditioned_grammar_is_consistent_and_renormalises_sentences(
    oracle, random_grammars, data
):
    grammar = data.draw(recursive_grammars(random_grammars))
    q = termination_probabilities(grammar)
    assume(q[grammar.start] > 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InconsistentGrammarWarning)
        conditioned = conditioned_on_termination(grammar)
    assert all(
        value == 1.0 for lhs, value in termination_probabilities(conditioned).items() if q[lhs] > 0
    )
    assert conditioned.structure == grammar.structure
    original = oracle.sentences(grammar, 4)
    renormalised = oracle.sentences(conditioned, 4)
    for sentence, prob in original.items():
        assert renormalised.get(sentence, 0.0) == pytest.approx(
            prob / q[grammar.start], rel=1e-9, abs=1e-15
        )


@pytest.mark.parametrize("p", [0.6, 0.75])
def test_next_on_an_inconsistent_catalan_conditions_on_finite_sentences(p):
    """P(end | a^k) = P(a^k) / P(finite sentence starting with a^k), in closed form."""
    grammar = catalan(p)
    q = (1.0 - p) / p
    parser = EarleyParser(grammar)
    with pytest.warns(InconsistentGrammarWarning, match=f"probability {q:.6g} of 1"):
        state = parser.prefix_state()
    assert state.log_prefix_probability == pytest.approx(math.log(q), abs=1e-12)
    shorter = 0.0
    for k in range(1, 25):
        state = state.extend("a")
        exact = catalan_sentence(p, k)
        prefix_mass = q - shorter  # the finite sentences a^n, n >= k
        assert state.log_prefix_probability == pytest.approx(math.log(prefix_mass), rel=1e-9)
        # P(sentence == prefix) = P(prefix) P(end | prefix)
        log_sentence = state.log_prefix_probability + math.log(state.next_distribution()[END])
        assert log_sentence == pytest.approx(math.log(exact), rel=1e-12)
        assert log_sentence == pytest.approx(parser.parse(["a"] * k).log_inside, abs=1e-9)
        assert state.next_distribution() == pytest.approx(
            {"a": 1.0 - exact / prefix_mass, "<end>": exact / prefix_mass}, abs=1e-9
        )
        shorter += exact


def test_a_branch_that_never_terminates_is_conditioned_away():
    """B never terminates with probability > 0, so START's finite sentences are just 'b'."""
    grammar = parse_grammar("START -> a B [0.5] | b [0.5]\nB -> x B [1.0] | c [0.0]")
    assert termination_probabilities(grammar) == {"START": 0.5, "B": 0.0}
    parser = EarleyParser(grammar)
    with pytest.warns(InconsistentGrammarWarning, match="probability 0.5 of 1"):
        assert parser.next_distribution([]) == {
            "a": 0.0,
            "x": 0.0,
            "c": 0.0,
            "b": 1.0,
            "<end>": 0.0,
        }
    assert parser.log_prefix_probability(["b"]) == pytest.approx(math.log(0.5))
    assert parser.log_prefix_probability(["a"]) == -math.inf


def test_no_finite_sentence_at_all_is_an_error():
    parser = EarleyParser(parse_grammar("S -> a S [1.0] | b [0.0]"))
    with pytest.raises(GrammarError, match="start symbol S derives no finite sentence"):
        parser.next_distribution([])
    with pytest.raises(GrammarError, match="derives no finite sentence"):
        sample_many(parse_grammar("S -> a S [1.0] | b [0.0]"), 1, np.random.default_rng(0))


def test_consistent_grammars_warn_nothing_and_are_returned_as_they_are(oracle):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for grammar in oracle.grammars.values():
            assert conditioned_on_termination(grammar) is grammar
            EarleyParser(grammar).next_distribution([])
        critical = catalan(0.5)
        assert conditioned_on_termination(critical) is critical


def test_sample_many_draws_finite_sentences_with_the_conditioned_probabilities():
    """S -> S S [0.6] | a [0.4]: lengths 1, 2, 3 have probability 0.4/q, 0.096/q, 0.0461/q with
    q = 2/3. Seed 0, 4,000 draws, 4 standard errors."""
    grammar = catalan(0.6)
    rng = np.random.default_rng(0)
    with pytest.warns(InconsistentGrammarWarning):
        sentences = sample_many(grammar, 4000, rng)
    lengths = Counter(len(s) for s in sentences)
    for n in (1, 2, 3):
        expected = catalan_sentence(0.6, n) / (2 / 3)
        standard_error = math.sqrt(expected * (1 - expected) / 4000)
        assert abs(lengths[n] / 4000 - expected) < 4 * standard_error


def test_a_large_recursive_component_uses_sparse_newton(monkeypatch):
    """A ring of 300 mutually recursive nonterminals, each N_i -> N_{i+1} N_{i+1} [p] | a:
    symmetric, so every q is the binary Catalan's; the sparse solver gets the same."""
    n, p = 300, 0.6
    lines = [f"N{i} -> N{(i + 1) % n} N{(i + 1) % n} [{p}] | a [{1 - p}]" for i in range(n)]
    grammar = parse_grammar("\n".join(lines))
    for limit in (consistency.DENSE_LIMIT, 10):
        monkeypatch.setattr(consistency, "DENSE_LIMIT", limit)
        q = termination_probabilities(grammar)
        assert all(value == pytest.approx((1 - p) / p, abs=1e-12) for value in q.values())
