"""The language of a sequence policy: exact enumeration against brute-force derivations."""

from __future__ import annotations

import pytest

from agents.errors import AgentError
from agents.ngram import NGramAgent
from agents.pcfg_policy import PCFGPolicy


@pytest.mark.parametrize("grammar_name", ["tictactoe_grammar", "toolbox_grammar"])
def test_pcfg_language_equals_enumerated_derivations(grammar_name, request, derivations):
    grammar = request.getfixturevalue(grammar_name)
    policy = PCFGPolicy(grammar, tuple(sorted(grammar.terminals)))
    expected = derivations(grammar)
    got = policy.language(max(len(s) for s in expected))
    assert set(got) == set(expected)
    for sentence, prob in expected.items():
        assert got[sentence] == pytest.approx(prob, abs=1e-12)
    shorter = policy.language(max(len(s) for s in expected) - 1)
    assert set(shorter) == {s for s in expected if len(s) < max(len(s) for s in expected)}


def test_an_exploding_walk_raises_instead_of_truncating():
    names = ("a", "b")
    agent = NGramAgent([("a", "b"), ("b", "a"), ("a",), ("b",)], names, order=1)
    assert len(agent.language(6)) == sum(2**k for k in range(1, 7))
    with pytest.raises(AgentError, match="lower max_length"):
        agent.language(30, max_prefixes=10_000)
