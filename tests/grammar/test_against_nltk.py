"""Viterbi log-probabilities agree with NLTK's ViterbiParser (log base 2 there)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from grammar.demos import read_demos
from grammar.earley import EarleyParser
from grammar.model import Grammar
from grammar.text import read_grammar

nltk = pytest.importorskip("nltk")
TOOLBOX_DATA = Path(__file__).resolve().parents[2] / "envs" / "toolbox" / "data"


def to_nltk(grammar: Grammar):
    from nltk.grammar import PCFG, Nonterminal, ProbabilisticProduction

    return PCFG(
        Nonterminal(grammar.start),
        [
            ProbabilisticProduction(
                Nonterminal(p.lhs),
                [Nonterminal(s) if grammar.is_nonterminal(s) else s for s in p.rhs],
                prob=p.prob,
            )
            for p in grammar.productions
        ],
    )


def nltk_viterbi(grammar: Grammar, sequence: tuple[str, ...]) -> float | None:
    parser = nltk.ViterbiParser(to_nltk(grammar))
    trees = list(parser.parse(list(sequence)))
    return trees[0].logprob() * math.log(2) if trees else None


def test_toolbox_demonstrations_agree_with_nltk():
    grammar = read_grammar(TOOLBOX_DATA / "toolbox_fig8.pcfg")
    parser = EarleyParser(grammar)
    for demo in read_demos(TOOLBOX_DATA / "toolbox.demos"):
        ours = parser.parse(demo).viterbi()
        assert ours is not None
        assert ours[0] == pytest.approx(nltk_viterbi(grammar, demo), abs=1e-9)


@pytest.mark.parametrize("name", ["catalan", "expression", "units", "finite", "tictactoe"])
def test_random_sentences_agree_with_nltk(oracle, name):
    grammar = oracle.grammars[name]
    parser = EarleyParser(grammar)
    rng = np.random.default_rng(4)
    sentences = [s for s in oracle.derivations(grammar, 7) if len(s) >= 2]
    for index in rng.permutation(len(sentences))[:15]:
        sentence = sentences[index]
        expected = nltk_viterbi(grammar, sentence)
        ours = parser.parse(sentence).viterbi()
        assert ours is not None and expected is not None
        assert ours[0] == pytest.approx(expected, abs=1e-9)
    # and outside the language both find nothing
    bad = (grammar.terminals[-1],) * 3 + (grammar.terminals[0],)
    if parser.parse(bad).parse_count == 0:
        assert nltk_viterbi(grammar, bad) is None
