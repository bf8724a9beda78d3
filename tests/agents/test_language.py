"""The languages of agents: exact scores against hand-computed oracles (replay, n-gram) and the
scores of sampled rollouts."""

from __future__ import annotations

import math
from itertools import product

import pytest

from agents.errors import AgentError
from agents.language import (
    bounded_support,
    score_model_language,
    score_rollouts,
    sentence_probability,
)
from agents.ngram import NGramAgent
from agents.replay import ReplayAgent

NAMES = ("a", "b", "c")
AB, BA = ("a", "b"), ("b", "a")


def test_replay_language_is_the_distinct_demonstrations():
    model = ReplayAgent([AB, AB, BA], NAMES).model
    score = score_model_language(model, {AB, BA, ("a", "a")})
    assert score.precision == pytest.approx(1.0)
    assert score.recall == pytest.approx(2 / 3)
    assert (score.support_size, score.support_precision) == (2, 1.0)
    # the mass is the demonstrations' frequencies
    assert sentence_probability(model, AB) == pytest.approx(2 / 3)
    assert sentence_probability(model, ("a", "a")) == 0.0


def test_bigram_mass_outside_the_valid_language_is_counted_exactly():
    # bigram over {ab, ba}: P(a|start) = P(b|start) = 1/2, P(b|a) = P(end|a) = 1/2, likewise
    # after b; so P(ab) = P(ba) = 1/8, and the chain's language (a, b alternating) is infinite.
    model = NGramAgent([AB, BA], NAMES).model
    score = score_model_language(model, {AB, BA})
    assert score.precision == pytest.approx(2 / 8)
    assert score.recall == 1.0
    assert score.support_size is None and score.support_precision is None
    assert bounded_support(model, 10) is None


def test_sentence_probability_agrees_with_the_enumerated_language():
    # an order-3 chain over three demonstrations: finite, so language() lists every sentence
    model = NGramAgent([("a", "b", "c"), ("a", "c"), ("b", "c")], NAMES, order=3).model
    language = model.language(6)
    assert math.isclose(sum(language.values()), 1.0)
    for sentence in product(NAMES, repeat=2):
        assert sentence_probability(model, sentence) == pytest.approx(language.get(sentence, 0))
    assert sentence_probability(model, ("a", "b", "c")) == pytest.approx(language[("a", "b", "c")])
    assert bounded_support(model, 3) == set(language)


def test_rollout_scores_count_prefixes_only_when_the_episode_succeeded():
    valid = {("x", "y", "home"), ("y", "x", "home")}
    sequences = [("x", "y"), ("x", "y"), ("y", "x", "home"), ("x", "x")]
    score = score_rollouts(sequences, [True, False, False, False], valid)
    assert score.precision == pytest.approx(2 / 4)  # the successful prefix and the full sentence
    assert score.recall == 1.0
    assert score.method == "rollouts (4 episodes)"
    with pytest.raises(AgentError):
        score_rollouts([], [], valid)
