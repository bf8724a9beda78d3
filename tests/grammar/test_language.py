"""The finite language of a PCFG (grammar.language), against the enumeration oracle of leftmost
derivations (tests/grammar/conftest.py) and Earley's inside probabilities."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.language import finite_language
from grammar.model import Grammar, Production
from grammar.text import parse_grammar

SETTINGS = settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.filter_too_much]
)


def positive(distribution: dict[tuple[str, ...], float]) -> dict[tuple[str, ...], float]:
    return {s: p for s, p in distribution.items() if p > 0.0}


def assert_same_distribution(
    ours: dict[tuple[str, ...], float], expected: dict[tuple[str, ...], float]
) -> None:
    assert set(ours) == set(expected)
    for sentence, prob in expected.items():
        assert ours[sentence] == pytest.approx(prob, rel=1e-12, abs=1e-300), sentence


@pytest.mark.parametrize("name", ["finite", "tictactoe"])
def test_the_finite_shared_grammars_match_the_enumeration_oracle(oracle, name):
    grammar = oracle.grammars[name]
    ours = finite_language(grammar)
    assert_same_distribution(ours, positive(oracle.sentences(grammar, 20)))
    assert math.fsum(ours.values()) == pytest.approx(1.0, abs=1e-12)


def test_an_ambiguous_sentence_gets_the_sum_over_its_derivations(oracle):
    grammar = oracle.grammars["finite"]
    trees = oracle.derivations(grammar, 20)[("a", "a", "b")]
    # S -> A B as (a)(a b) and (a a)(b); S -> C as (a a b) and (A b) with A -> a a
    assert trees.count == 4
    ours = finite_language(grammar)
    assert ours[("a", "a", "b")] == pytest.approx(trees.inside, rel=1e-12)
    assert ours[("a", "a", "b")] > max(trees.probs)
    parser = EarleyParser(grammar)
    for sentence, prob in ours.items():
        assert math.exp(parser.parse(sentence).log_inside) == pytest.approx(prob, rel=1e-12)


@pytest.mark.parametrize("name", ["catalan", "expression", "units"])
def test_a_recursive_grammar_is_refused_as_infinite(oracle, name):
    with pytest.raises(GrammarError, match="the language is infinite"):
        finite_language(oracle.grammars[name])


def test_recursion_below_the_start_is_named():
    grammar = parse_grammar(
        "S -> a B [1.0]\nB -> b [0.5] | LIST [0.5]\nLIST -> c LIST [0.5] | c [0.5]"
    )
    with pytest.raises(GrammarError, match="S reaches recursion through LIST") as error:
        finite_language(grammar)
    assert error.value.rule == "LIST"


def test_mutual_recursion_names_every_nonterminal_of_the_cycle():
    grammar = parse_grammar("S -> A [1.0]\nA -> a B [0.5] | a [0.5]\nB -> b A [0.5] | b [0.5]")
    with pytest.raises(GrammarError, match="recursion through A, B"):
        finite_language(grammar)


def test_recursion_only_through_probability_zero_productions_leaves_the_language_finite():
    grammar = parse_grammar("S -> a A [1.0] | b [0.0]\nA -> c [0.7] | d [0.3] | a A [0.0]")
    assert finite_language(grammar) == pytest.approx({("a", "c"): 0.7, ("a", "d"): 0.3})


def test_a_branch_that_never_terminates_carries_the_missing_probability():
    # A -> A b [1.0] derives no finite string: its half of S's probability is on infinite
    # derivations, so the finite sentences sum to the termination probability 0.5.
    grammar = parse_grammar("S -> a [0.5] | A [0.5]\nA -> A b [1.0] | c [0.0]")
    assert finite_language(grammar) == {("a",): 0.5}


def test_a_grammar_without_any_finite_sentence_of_positive_probability_is_refused():
    grammar = parse_grammar("S -> A [1.0] | a [0.0]\nA -> A b [1.0] | c [0.0]")
    with pytest.raises(GrammarError, match="derives no finite sentence"):
        finite_language(grammar)


def test_the_size_limit_is_exact_and_checked_before_the_whole_language_is_built():
    # 2^10 sentences: ten independent binary slots.
    slots = " ".join(f"X{i}" for i in range(10))
    text = f"S -> {slots} [1.0]\n" + "\n".join(
        f"X{i} -> a{i} [0.5] | b{i} [0.5]" for i in range(10)
    )
    grammar = parse_grammar(text)
    assert len(finite_language(grammar, max_sentences=1024)) == 1024
    with pytest.raises(GrammarError, match="more than 1023 sentences"):
        finite_language(grammar, max_sentences=1023)
    # The prefix of S's production already holds 2^6 strings: refused there, naming S.
    with pytest.raises(GrammarError, match=r"more than 40 sentences \(S alone") as error:
        finite_language(grammar, max_sentences=40)
    assert error.value.rule == "S"


def test_max_sentences_must_be_positive(oracle):
    with pytest.raises(ValueError, match="max_sentences"):
        finite_language(oracle.grammars["tictactoe"], max_sentences=0)


NONTERMINALS = ("S", "A", "B")
TERMINALS = ("a", "b")


@st.composite
def acyclic_grammars(draw: st.DrawFn) -> Grammar:
    """Grammars whose nonterminal i uses only nonterminals j > i (no recursion), with
    probability-0 productions, ambiguity by chance, and optionally a probability-0 production
    back to the start (recursion the PCFG never takes)."""
    count = draw(st.integers(1, len(NONTERMINALS)))
    productions: list[Production] = []
    for i, lhs in enumerate(NONTERMINALS[:count]):
        symbols = st.sampled_from(TERMINALS + NONTERMINALS[i + 1 : count])
        rhss = draw(
            st.lists(
                st.lists(symbols, min_size=1, max_size=2).map(tuple),
                min_size=1,
                max_size=3,
                unique=True,
            )
        )
        weights = [draw(st.integers(0, 3)) for _ in rhss]
        assume(sum(weights) > 0)
        productions += [
            Production(lhs, r, w / sum(weights)) for r, w in zip(rhss, weights, strict=True)
        ]
    if draw(st.booleans()):
        productions.append(Production(NONTERMINALS[count - 1], ("a", "S"), 0.0))
    try:
        return Grammar(tuple(productions))
    except GrammarError:
        assume(False)
        raise


@SETTINGS
@given(acyclic_grammars())
def test_random_finite_grammars_match_the_oracle_and_sum_to_one(oracle, grammar):
    expected = positive(oracle.sentences(grammar, 2 ** len(NONTERMINALS)))
    ours = finite_language(grammar)
    assert_same_distribution(ours, expected)
    assert math.fsum(ours.values()) == pytest.approx(1.0, abs=1e-9)
    parser = EarleyParser(grammar)
    for sentence, prob in ours.items():
        assert math.exp(parser.parse(sentence).log_inside) == pytest.approx(prob, rel=1e-9)
