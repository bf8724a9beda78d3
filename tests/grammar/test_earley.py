"""The Earley parser against the enumeration oracle (conftest.py), to 1e-9."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from grammar.earley import EarleyParser, ImpossiblePrefixError
from grammar.errors import GrammarError
from grammar.forest import ParseForest
from grammar.model import Grammar, Production
from grammar.prefix import END
from grammar.text import parse_grammar

TOL = 1e-9
MAX_LENGTH = {"catalan": 6, "expression": 7, "units": 6, "finite": 4, "tictactoe": 5}


def candidate_sequences(
    terminals: tuple[str, ...], max_length: int, sentences: list[tuple[str, ...]]
) -> list[tuple[str, ...]]:
    """The sentences, all short sequences, and every sentence with one symbol changed."""
    out = dict.fromkeys(sentences)
    for n in range(1, max_length + 1):
        if len(terminals) ** n > 2000:
            break
        out.update(dict.fromkeys(itertools.product(terminals, repeat=n)))
    for sentence in sentences[:100]:
        for i, t in itertools.product(range(len(sentence)), terminals):
            out[sentence[:i] + (t,) + sentence[i + 1 :]] = None
    return list(out)


@pytest.mark.parametrize("name", sorted(MAX_LENGTH))
def test_forest_matches_enumeration(oracle, name):
    grammar = oracle.grammars[name]
    limit = MAX_LENGTH[name]
    truth = oracle.derivations(grammar, limit)
    parser = EarleyParser(grammar)
    checked = 0
    for sequence in candidate_sequences(grammar.terminals, limit, sorted(truth)):
        forest = parser.parse(sequence)
        expected = truth.get(sequence)
        if expected is None:
            assert forest.parse_count == 0
            assert forest.log_inside == -math.inf
            assert forest.log_average == -math.inf
            assert forest.viterbi() is None
            continue
        checked += 1
        assert forest.parse_count == expected.count
        assert forest.log_inside == pytest.approx(math.log(expected.inside), abs=TOL)
        average = math.log(expected.inside / expected.count)
        assert forest.log_average == pytest.approx(average, abs=TOL)
        log_prob, tree = forest.viterbi()
        assert log_prob == pytest.approx(math.log(max(expected.probs)), abs=TOL)
        assert tree.leaves() == sequence
        productions = grammar.productions
        uses = tuple(
            productions.index(next(p for p in productions if (p.lhs, p.rhs) == used))
            for used in tree.productions()
        )
        assert uses in expected.uses
        assert math.fsum(math.log(productions[i].prob) for i in uses) == pytest.approx(log_prob)
        # Expected counts: sum over trees of P(tree | sequence) * uses.
        counts = np.zeros(len(productions))
        for prob, used in zip(expected.probs, expected.uses, strict=True):
            for i in used:
                counts[i] += prob / expected.inside
        log_z, got = forest.expected_counts()
        assert log_z == pytest.approx(forest.log_inside, abs=TOL)
        np.testing.assert_allclose(got, counts, atol=TOL)
    assert checked == len(truth)


@pytest.mark.parametrize("name", sorted(MAX_LENGTH))
def test_reweighted_forest_matches_enumeration(oracle, name):
    """log_inside_with / expected_counts / viterbi_with reuse the forest under new weights."""
    grammar = oracle.grammars[name]
    rng = np.random.default_rng(3)
    probs = {}
    for prods in grammar.rules().values():
        weights = rng.dirichlet(np.ones(len(prods)))
        probs.update({(p.lhs, p.rhs): float(w) for p, w in zip(prods, weights, strict=True)})
    other = Grammar(
        tuple(Production(p.lhs, p.rhs, probs[(p.lhs, p.rhs)]) for p in grammar.productions),
        grammar.start,
    )
    log_probs = np.array([p.log_prob for p in other.productions])
    parser, fresh = EarleyParser(grammar), EarleyParser(other)
    truth = oracle.derivations(other, MAX_LENGTH[name])
    for sequence in list(truth)[:40]:
        forest, reference = parser.parse(sequence), fresh.parse(sequence)
        assert forest.log_inside_with(log_probs) == pytest.approx(
            math.log(truth[sequence].inside), abs=TOL
        )
        assert forest.viterbi_with(log_probs)[0] == pytest.approx(reference.viterbi()[0], abs=TOL)
        np.testing.assert_allclose(
            forest.expected_counts(log_probs)[1], reference.expected_counts()[1], atol=TOL
        )


@pytest.mark.parametrize("name", sorted(MAX_LENGTH))
def test_vectorised_recursions_equal_loops(oracle, name, monkeypatch):
    grammar = oracle.grammars[name]
    parser = EarleyParser(grammar)
    rng = np.random.default_rng(5)
    sequences = list(oracle.derivations(grammar, MAX_LENGTH[name]))[:30]
    noisy = np.array([p.log_prob for p in grammar.productions]) + rng.normal(
        0, 0.2, len(grammar.productions)
    )
    with_zero = noisy.copy()
    with_zero[int(np.argmin(noisy))] = -math.inf  # probability-0 production: -inf values
    for sequence in sequences:
        monkeypatch.setattr(ParseForest, "VECTORISE_ABOVE", 10**9)
        loops = parser.parse(sequence)
        assert loops._plan is None  # decided (and cached) on first use
        monkeypatch.setattr(ParseForest, "VECTORISE_ABOVE", -1)
        vectorised = parser.parse(sequence)
        assert vectorised._plan is not None
        assert vectorised.parse_count == loops.parse_count
        for log_probs in (noisy, with_zero):
            assert vectorised.log_inside_with(log_probs) == pytest.approx(
                loops.log_inside_with(log_probs), abs=TOL
            )
            best_v, tree_v = vectorised.viterbi_with(log_probs)
            best_l, tree_l = loops.viterbi_with(log_probs)
            assert best_v == pytest.approx(best_l, abs=TOL)
            assert str(tree_v) == str(tree_l)
            np.testing.assert_allclose(
                vectorised.expected_counts(log_probs)[1],
                loops.expected_counts(log_probs)[1],
                atol=TOL,
            )


@pytest.mark.parametrize("name", sorted(MAX_LENGTH))
def test_next_distribution_matches_enumeration(oracle, name):
    """Finite languages: exact. Infinite ones: enumeration to a length where the rest is tiny."""
    grammar = oracle.grammars[name]
    parser = EarleyParser(grammar)
    if name in oracle.finite:
        sentences = oracle.sentences(grammar, 50)
        assert math.fsum(sentences.values()) == pytest.approx(1.0, abs=TOL)
        tolerance = TOL
    else:
        sentences = oracle.sentences(grammar, MAX_LENGTH[name] + 2)
        tolerance = None
    prefixes = {s[:k] for s in sentences for k in range(len(s) + 1)}
    for prefix in sorted(prefixes, key=lambda p: (len(p), p)):
        if tolerance is None and len(prefix) > 3:
            continue
        got = parser.next_distribution(prefix)
        # Consistency with independent computations: the prefix chart one symbol further, and
        # the parse forest of the prefix itself (P(end | w) P(w ...) = P(w)).
        log_prefix = parser.log_prefix_probability(prefix)
        truncated = math.fsum(p for s, p in sentences.items() if s[: len(prefix)] == prefix)
        assert log_prefix >= math.log(truncated) - TOL
        for terminal in grammar.terminals:
            extended = parser.log_prefix_probability((*prefix, terminal))
            assert got[terminal] == pytest.approx(math.exp(extended - log_prefix), abs=TOL)
        sentence = parser.parse(prefix).log_inside if prefix else -math.inf
        assert got["<end>"] == pytest.approx(math.exp(sentence - log_prefix), abs=TOL)
        assert math.fsum(got.values()) == pytest.approx(1.0, abs=1e-12)
        assert set(got) == {*grammar.terminals, "<end>"}
        if tolerance is not None:
            expected = oracle.next(sentences, prefix, grammar.terminals)
            for key, value in expected.items():
                assert got[key] == pytest.approx(value, abs=tolerance), (prefix, key)
            mass = math.fsum(p for s, p in sentences.items() if s[: len(prefix)] == prefix)
            assert parser.log_prefix_probability(prefix) == pytest.approx(math.log(mass), abs=TOL)


def test_prefix_probability_with_left_recursion():
    """S -> S a [0.3] | b [0.7]: P(b a^k ...) = 0.3^k; P(end | b a^k) = 0.7."""
    parser = EarleyParser(parse_grammar("S -> S a [0.3] | b [0.7]"))
    for k in range(6):
        prefix = ("b",) + ("a",) * k
        assert parser.log_prefix_probability(prefix) == pytest.approx(k * math.log(0.3), abs=TOL)
        got = parser.next_distribution(prefix)
        assert got["<end>"] == pytest.approx(0.7, abs=TOL)
        assert got["a"] == pytest.approx(0.3, abs=TOL)
    assert parser.next_distribution(()) == pytest.approx({"a": 0.0, "b": 1.0, "<end>": 0.0})


def test_prefix_state_is_incremental_and_persistent(oracle):
    grammar = oracle.grammars["expression"]
    parser = EarleyParser(grammar)
    state = parser.prefix_state()
    assert state.log_prefix_probability == 0.0
    branch_a = state.extend("x").extend("plus")
    branch_b = state.extend("lp")
    assert branch_a.next_distribution() == pytest.approx(parser.next_distribution(["x", "plus"]))
    assert branch_b.next_distribution() == pytest.approx(parser.next_distribution(["lp"]))
    assert state.next_distribution() == pytest.approx(parser.next_distribution([]))
    dead = state.extend("rp")
    assert dead.log_prefix_probability == -math.inf
    with pytest.raises(ImpossiblePrefixError, match="starts with 'rp'"):
        dead.next_distribution()
    assert dead.extend("x").log_prefix_probability == -math.inf
    full = parser.prefix_state(["x", "times", "x"])
    log_sentence = full.log_prefix_probability + math.log(full.next_distribution()[END])
    assert log_sentence == pytest.approx(parser.parse(["x", "times", "x"]).log_inside, abs=TOL)


def test_impossible_prefix_and_unknown_symbols(oracle):
    parser = EarleyParser(oracle.grammars["tictactoe"])
    with pytest.raises(ImpossiblePrefixError):
        parser.next_distribution(["home"])
    assert parser.log_prefix_probability(["home"]) == -math.inf
    with pytest.raises(GrammarError, match="'pik_near' at position 1 is not a terminal"):
        parser.parse(["pik_near", "close"])
    with pytest.raises(GrammarError, match="'TO' at position 2 is a nonterminal"):
        parser.parse(["pick_near", "TO"])
    with pytest.raises(GrammarError, match="'nope'"):
        parser.next_distribution(["pick_near", "nope"])
    with pytest.raises(GrammarError, match="'nope'"):
        parser.prefix_state().extend("nope")
    assert not isinstance(GrammarError("x"), ImpossiblePrefixError)


def test_empty_sequence_and_probability_zero_productions():
    grammar = parse_grammar("S -> a S [1.0] | a [0.0]")
    parser = EarleyParser(grammar)
    assert parser.parse([]).parse_count == 0
    forest = parser.parse(["a", "a"])
    assert forest.parse_count == 1
    assert forest.log_inside == -math.inf and forest.log_average == -math.inf
    log_prob, tree = forest.viterbi()
    assert log_prob == -math.inf and str(tree) == "(S a (S a))"
    assert forest.expected_counts()[1].tolist() == [0.0, 0.0]


def test_long_sequences_are_stable():
    """Hundreds of symbols: log space, iterative tree building, exact big parse counts."""
    right = EarleyParser(parse_grammar("S -> a S [0.9] | a [0.1]"))
    left = EarleyParser(parse_grammar("S -> S a [0.9] | a [0.1]"))
    n = 600
    for parser in (right, left):
        forest = parser.parse(["a"] * n)
        expected = (n - 1) * math.log(0.9) + math.log(0.1)
        assert forest.log_inside == pytest.approx(expected, rel=1e-12)
        log_prob, tree = forest.viterbi()
        assert log_prob == pytest.approx(expected, rel=1e-12)
        assert len(tree.leaves()) == n and str(tree).count("(S") == n
        # P(a^n ...) = sum over m >= n of 0.9^(m-1) 0.1 = 0.9^(n-1)
        assert parser.log_prefix_probability(["a"] * n) == pytest.approx(
            (n - 1) * math.log(0.9), rel=1e-9
        )
    # Catalan: a^n has Catalan(n - 1) trees, each of probability p^(n-1) q^n.
    catalan = EarleyParser(parse_grammar("S -> S S [0.4] | a [0.6]"))
    n = 60
    forest = catalan.parse(["a"] * n)
    trees = math.comb(2 * (n - 1), n - 1) // n
    assert forest.parse_count == trees
    expected = math.log(trees) + (n - 1) * math.log(0.4) + n * math.log(0.6)
    assert forest.log_inside == pytest.approx(expected, rel=1e-12)
    assert forest.log_average == pytest.approx(expected - math.log(trees), rel=1e-12)
    assert forest.expected_counts()[1] == pytest.approx([n - 1, n])


def test_item_and_tree_printing(oracle):
    parser = EarleyParser(oracle.grammars["tictactoe"])
    sequence = ["pick_near", "close", "place_left", "open", "home"]
    columns = [[str(item) for item in column] for column in parser.chart(sequence)]
    assert "TO -> LEFT . home (1)" in columns[4]
    assert "LEFT -> close . place_left open (1)" in columns[2]
    assert "START -> MOVE . (0)" in columns[5]
    _, tree = parser.parse(sequence).viterbi()
    assert str(tree) == "(START (MOVE pick_near (TO (LEFT close place_left open) home)))"


def test_toolbox_demonstrations_parse_under_fig8(toolbox):
    grammar, demos = toolbox
    parser = EarleyParser(grammar)
    for demo in demos:
        forest = parser.parse(demo)
        assert len(demo) == 40
        assert forest.parse_count == 1
        assert forest.log_inside == pytest.approx(forest.viterbi()[0])
    # The start symbol chooses between ASSEMBLE_SB (two ways) and ASSEMBLE_BB.
    probabilities = sorted(math.exp(parser.parse(d).log_inside) for d in demos)
    assert probabilities == pytest.approx([0.25, 0.25, 0.5])


@pytest.fixture
def toolbox() -> tuple[Grammar, list[tuple[str, ...]]]:
    from pathlib import Path

    from grammar.demos import read_demos
    from grammar.text import read_grammar

    data = Path(__file__).resolve().parents[2] / "envs" / "toolbox" / "data"
    return read_grammar(data / "toolbox_fig8.pcfg"), read_demos(data / "toolbox.demos")


def test_left_corner_cycle_of_probability_one_is_a_clear_error():
    """S -> S a [1.0] | b [0.0]: no sentence has probability > 0; prefixes are undefined."""
    parser = EarleyParser(parse_grammar("S -> S a [1.0] | b [0.0]"))
    assert parser.parse(["b", "a"]).parse_count == 1
    with pytest.raises(GrammarError, match="left-corner relation has a cycle of probability 1"):
        parser.next_distribution([])
