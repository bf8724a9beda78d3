"""Inside-outside EM: relative frequencies, monotonicity, forest reuse, zero counts; the
likelihoods, eq. (4)'s average included."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.forest import ParseForest
from grammar.inside_outside import EMProblem, inside_outside, log_likelihood, parse_numbered_demos
from grammar.sampling import sample_many
from grammar.text import parse_grammar


def test_one_round_on_unambiguous_grammar_gives_relative_frequencies(oracle):
    grammar = oracle.grammars["tictactoe"]
    demos = sample_many(grammar, 37, np.random.default_rng(11))
    uses: Counter[tuple[str, tuple[str, ...]]] = Counter()
    parser = EarleyParser(grammar)
    for demo in demos:
        _, tree = parser.parse(demo).viterbi()  # the only tree
        uses.update(tree.productions())
    result = inside_outside(grammar, demos, max_rounds=1)
    assert result.rounds == 1
    for production in result.grammar.productions:
        total = sum(n for (lhs, _), n in uses.items() if lhs == production.lhs)
        expected = uses[(production.lhs, production.rhs)] / total
        assert production.prob == pytest.approx(expected, abs=1e-12)


def test_one_round_equals_enumerated_expected_counts(oracle):
    """Ambiguous grammar: one round = oracle posterior counts, normalised per nonterminal."""
    grammar = oracle.grammars["finite"]
    truth = oracle.derivations(grammar, 4)
    demos = [("a", "a", "b"), ("a", "a", "b"), ("a", "b"), ("a", "a", "a", "b")]
    counts = np.zeros(len(grammar.productions))
    for demo in demos:
        d = truth[demo]
        for prob, used in zip(d.probs, d.uses, strict=True):
            for i in used:
                counts[i] += prob / d.inside
    result = inside_outside(grammar, demos, max_rounds=1)
    for i, production in enumerate(result.grammar.productions):
        same = [j for j, p in enumerate(grammar.productions) if p.lhs == production.lhs]
        assert production.prob == pytest.approx(counts[i] / counts[same].sum(), abs=1e-12)
    expected_ll = sum(math.log(truth[d].inside) for d in demos)
    assert result.history[0] == pytest.approx(expected_ll, abs=1e-12)


@pytest.mark.parametrize(("name", "seed"), [("catalan", 0), ("expression", 1), ("units", 2)])
def test_em_never_lowers_the_likelihood(oracle, name, seed):
    grammar = oracle.grammars[name]
    rng = np.random.default_rng(seed)
    demos = [s for s in sample_many(grammar, 60, rng) if len(s) <= 12][:25]
    result = inside_outside(grammar, demos, max_rounds=30, tolerance=0.0)
    history = np.array(result.history)
    assert len(history) >= 2
    assert np.all(np.diff(history) >= -1e-9)
    assert history[-1] > history[0]
    assert result.log_likelihood == history[-1]
    assert log_likelihood(result.grammar, demos) == pytest.approx(result.log_likelihood)


def test_forests_are_reused_and_multiplicity_counts(oracle):
    grammar = oracle.grammars["catalan"]
    demos = [("a", "b", "a"), ("a", "a"), ("a", "b", "a"), ("b", "a", "b", "a")]
    parser = EarleyParser(grammar)
    forests = {tuple(d): parser.parse(d) for d in set(demos)}
    reused = inside_outside(grammar, demos, max_rounds=5, forests=forests)
    fresh = inside_outside(grammar, demos, max_rounds=5)
    assert reused == fresh  # frozen dataclass: deterministic, same numbers
    # Duplicates are weights: listing a demo twice equals weighting it twice.
    problem = EMProblem(grammar, demos)
    assert problem.weights == [2.0, 1.0, 1.0]
    single = EMProblem(grammar, [("a", "b", "a")])
    ll_two, counts_two = problem.e_step(problem.initial_probs)
    ll_one, counts_one = single.e_step(single.initial_probs)
    rest = EMProblem(grammar, [("a", "a"), ("b", "a", "b", "a")])
    ll_rest, counts_rest = rest.e_step(rest.initial_probs)
    assert ll_two == pytest.approx(2 * ll_one + ll_rest)
    np.testing.assert_allclose(counts_two, 2 * counts_one + counts_rest)


def test_zero_counts_get_probability_zero_and_unused_rules_keep_theirs():
    grammar = parse_grammar(
        "S -> A [0.5] | B [0.3] | a C [0.2]\nA -> a [0.6] | a a [0.4]\nB -> b [1.0]\n"
        "C -> c [0.25] | d [0.75]"
    )
    result = inside_outside(grammar, [("a",), ("a",), ("a", "a")], max_rounds=3)
    probs = {(p.lhs, p.rhs): p.prob for p in result.grammar.productions}
    assert probs[("S", ("B",))] == 0.0  # expected count 0
    assert probs[("S", ("A",))] == 1.0
    assert probs[("A", ("a",))] == pytest.approx(2 / 3)
    assert probs[("C", ("c",))] == 0.25 and probs[("C", ("d",))] == 0.75  # C is never used
    assert result.grammar.structure == grammar.structure


def test_probability_zero_demonstrations_raise():
    grammar = parse_grammar("S -> a [1.0] | b [0.0]")
    with pytest.raises(GrammarError, match="'b' has probability 0 .*only probability-0 parses"):
        inside_outside(grammar, [("a",), ("b",)])
    with pytest.raises(GrammarError, match=r"'a a' has probability 0 .*\(no parse\)"):
        inside_outside(grammar, [("a", "a")])
    with pytest.raises(GrammarError, match="'zz'"):
        inside_outside(grammar, [("zz",)])
    with pytest.raises(GrammarError, match="at least one demonstration"):
        inside_outside(grammar, [])


def test_average_and_plain_likelihood(oracle):
    grammar = oracle.grammars["catalan"]
    demos = [("a", "a", "a"), ("a", "b")]
    truth = oracle.derivations(grammar, 3)
    plain = sum(math.log(truth[d].inside) for d in demos)
    average = sum(math.log(truth[d].inside / truth[d].count) for d in demos)
    assert log_likelihood(grammar, demos) == pytest.approx(plain, abs=1e-12)
    assert log_likelihood(grammar, demos, average=True) == pytest.approx(average, abs=1e-12)
    assert log_likelihood(parse_grammar("S -> a b"), [("a",)]) == -math.inf


def test_the_average_counts_only_parses_of_positive_probability():
    """Eq. (4)'s |parse(d, G)| counts the trees of probability > 0: a probability-0 production
    neither dilutes the average nor changes it when added or removed."""
    without = parse_grammar("S -> A b [1.0]\nA -> a [1.0]")
    with_zero = parse_grammar("S -> A b [1.0] | B b [0.0]\nA -> a [1.0]\nB -> a [1.0]")
    forest = EarleyParser(with_zero).parse(["a", "b"])
    assert forest.parse_count == 2 and forest.positive_parse_count == 1
    assert forest.log_average == 0.0 == forest.log_inside
    demos = [("a", "b"), ("a", "b")]
    assert log_likelihood(with_zero, demos, average=True) == 0.0
    assert log_likelihood(without, demos, average=True) == 0.0
    # Under other probabilities of the same productions both trees count again.
    half = np.log([0.5, 0.5, 1.0, 1.0])
    assert forest.positive_parse_count_with(half) == 2
    assert forest.log_average_with(half) == pytest.approx(math.log((0.5 + 0.5) / 2))


@pytest.mark.parametrize("vectorise_above", [10**9, -1])
@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_positive_parse_counts_match_enumeration(oracle, random_grammars, data, vectorise_above):
    """Random grammars with probability-0 productions; both count recursions (loops, levels)."""
    grammar = data.draw(random_grammars(("S", "A"), ("a", "b"), 3, 2))
    parser = EarleyParser(grammar)
    original = ParseForest.VECTORISE_ABOVE
    ParseForest.VECTORISE_ABOVE = vectorise_above
    try:
        for sentence, trees in oracle.derivations(grammar, 5).items():
            forest = parser.parse(sentence)
            positive = sum(prob > 0.0 for prob in trees.probs)
            assert forest.parse_count == trees.count
            assert forest.positive_parse_count == positive
            expected = math.log(trees.inside / positive) if positive else -math.inf
            assert forest.log_average == pytest.approx(expected, abs=1e-9)
    finally:
        ParseForest.VECTORISE_ABOVE = original


def test_zero_rounds_only_evaluates(oracle):
    grammar = oracle.grammars["tictactoe"]
    demos = [("pick_far", "close", "place_right", "open", "home")]
    result = inside_outside(grammar, demos, max_rounds=0)
    assert result.rounds == 0 and result.grammar == grammar
    assert result.history == (pytest.approx(math.log(0.6 * 0.53)),)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"max_rounds": -1}, "max_rounds must be >= 0"),
        ({"tolerance": math.nan}, "tolerance must be a number"),
    ],
)
def test_bad_em_settings_raise(options, message):
    grammar = parse_grammar("S -> a S | a")
    with pytest.raises(GrammarError, match=message):
        inside_outside(grammar, [("a",), ("a", "a")], **options)


def test_parse_numbered_demos_names_the_line():
    grammar = parse_grammar("S -> a S | a")
    forests = parse_numbered_demos(grammar, [(1, ("a",)), (3, ("a", "a")), (4, ("a",))], "d.txt")
    assert list(forests) == [("a",), ("a", "a")]
    with pytest.raises(GrammarError, match=r"d\.txt:2: unknown primitive 'b'"):
        parse_numbered_demos(grammar, [(1, ("a",)), (2, ("a", "b"))], "d.txt")
    grammar = parse_grammar("S -> a b | b")
    with pytest.raises(GrammarError, match=r"^d\.txt:5: not in the language of g\.pcfg$"):
        parse_numbered_demos(grammar, [(2, ("b",)), (5, ("b", "a"))], "d.txt", "g.pcfg")


def test_minus_infinite_tolerance_runs_every_round():
    grammar = parse_grammar("S -> a S | a")
    result = inside_outside(grammar, [("a",), ("a", "a")], max_rounds=7, tolerance=-math.inf)
    assert result.rounds == 7
