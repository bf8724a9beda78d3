"""The evaluation loop: Wilson intervals, cost counting, coverage of the valid language."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from agents.evaluation import (
    covered_sentences,
    evaluate_agent,
    paired_difference_interval,
    wilson_interval,
)
from agents.pcfg_policy import PCFGPolicy

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"


@pytest.mark.parametrize(
    ("successes", "trials", "low", "high"),
    [  # by hand from the Wilson formula with z = 1.95996
        (0, 10, 0.0, 0.27753),
        (5, 10, 0.23659, 0.76341),
        (10, 10, 0.72247, 1.0),
        (19, 20, 0.76387, 0.99112),
    ],
)
def test_wilson_interval(successes, trials, low, high):
    assert wilson_interval(successes, trials) == pytest.approx((low, high), abs=1e-5)


def test_counts_steps_success_and_coverage(tictactoe_grammar, languages):
    env = gym.make(TTT)
    policy = PCFGPolicy(
        tictactoe_grammar, env.unwrapped.primitive_names, rng=np.random.default_rng(0)
    )
    result = evaluate_agent(policy, env, 40, seed=0, language=languages[TTT])
    assert result.successes == 40 and result.success_rate == 1.0
    assert result.env_steps == 200 and result.mean_length == 5.0
    assert result.physics_steps == 100 * result.env_steps  # the symbolic env's 100 per primitive
    assert result.distinct_valid == result.distinct_successful == 4 == result.language_size


def test_greedy_collapses_onto_one_sequence(tictactoe_grammar, languages):
    env = gym.make(TTT)
    policy = PCFGPolicy(tictactoe_grammar, env.unwrapped.primitive_names)
    result = evaluate_agent(policy, env, 10, seed=0, deterministic=True, language=languages[TTT])
    assert result.distinct_valid == 1 and result.success_rate == 1.0


class _AlwaysHome:
    uses_masks = False

    def predict(
        self, observation, state=None, episode_start=None, deterministic=False, action_masks=None
    ):
        return np.array(4), state  # "home": never a turn


def test_failures_count_as_failures(languages):
    env = gym.make(TTT)
    result = evaluate_agent(_AlwaysHome(), env, 5, seed=0, language=languages[TTT])
    assert result.successes == 0 and result.mean_length == 10.0  # truncated after 10
    assert result.success_high == pytest.approx(0.43448, abs=1e-5)


def test_covered_sentences_accepts_prefixes():
    language = {("a", "b", "c"), ("a", "c", "c")}
    assert covered_sentences({("a", "b")}, language) == {("a", "b", "c")}
    assert covered_sentences({("b",)}, language) == set()


def test_paired_difference_interval_is_newcombes_method_10():
    # Newcombe (1998) Table II, example (a): 36 pairs both succeed, 12 only the first, 2 only
    # the second; method 10 gives 0.2000 with 0.0569 to 0.3404
    first = [True] * 48 + [False] * 2
    second = [True] * 36 + [False] * 12 + [True] * 2
    difference, low, high = paired_difference_interval(first, second)
    assert (round(difference, 4), round(low, 4), round(high, 4)) == (0.2, 0.0569, 0.3404)
    # reversed, the interval mirrors
    assert paired_difference_interval(second, first) == pytest.approx(
        (-0.2, -0.3404, -0.0569), abs=1e-4
    )
    # equal outcomes: 0, inside an interval as wide as the Wilson intervals allow
    same = [True] * 30
    difference, low, high = paired_difference_interval(same, same)
    assert difference == 0.0 and low < 0.0 < high and high == pytest.approx(-low)
    with pytest.raises(ValueError, match="equal, positive length"):
        paired_difference_interval([True], [True, False])
