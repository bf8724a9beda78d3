"""PPO gating variants: a tiny training run each, save and load, masks honoured."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest

from agents.evaluation import evaluate_agent
from agents.gating import GatingAgent
from agents.registry import load_saved_agent
from agents.training import CURVE_FIELDS, train_gating

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"


@pytest.mark.parametrize("kind", ["ppo", "maskable-ppo", "grammar-ppo"])
def test_trains_saves_and_loads(kind, tmp_path, tictactoe_grammar, languages):
    result = train_gating(
        kind,
        TTT,
        256,
        seed=0,
        out_dir=tmp_path,
        grammar=tictactoe_grammar,
        eval_every=128,
        eval_episodes=5,
        language=languages[TTT],
    )
    assert result.env_steps == 256 and result.physics_steps == 100 * 256
    with (tmp_path / "learning_curve.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == CURVE_FIELDS
    assert [int(r["env_steps"]) for r in rows] == [0, 128, 256]
    assert list((tmp_path / "tensorboard").rglob("events.out.tfevents.*")), "no TensorBoard log"

    loaded = load_saved_agent(tmp_path / "agent")
    assert isinstance(loaded, GatingAgent) and loaded.kind == kind
    assert (loaded.grammar is not None) == (kind == "grammar-ppo")
    env = gym.make(TTT)
    obs, _ = env.reset(seed=3)
    masks = env.unwrapped.action_masks()
    wrapped = result.agent.wrap_env(gym.make(TTT))
    wrapped.reset(seed=3)
    if kind == "grammar-ppo":
        masks = wrapped.action_masks()
    batch = np.stack([obs] * 8)
    for agent in (result.agent, loaded):  # identical greedy actions before and after loading
        action, _ = agent.predict(batch, deterministic=True, action_masks=np.stack([masks] * 8))
        if agent is result.agent:
            expected = action
    np.testing.assert_array_equal(action, expected)


def test_grammar_ppo_never_leaves_the_grammar(tmp_path, tictactoe_grammar, languages):
    result = train_gating(
        "grammar-ppo",
        TTT,
        128,
        seed=1,
        out_dir=tmp_path,
        grammar=tictactoe_grammar,
        eval_every=128,
        eval_episodes=5,
        language=languages[TTT],
    )
    evaluation = evaluate_agent(result.agent, gym.make(TTT), 30, seed=0, language=languages[TTT])
    # Every sequence the grammar allows is a valid turn here, so masking alone gives success.
    assert evaluation.success_rate == 1.0
    assert evaluation.distinct_successful == evaluation.distinct_valid


def test_maskable_ppo_never_picks_an_infeasible_primitive(tmp_path, languages):
    result = train_gating(
        "maskable-ppo",
        TTT,
        128,
        seed=2,
        out_dir=tmp_path,
        eval_every=128,
        eval_episodes=2,
        language=languages[TTT],
    )
    env = gym.make(TTT)
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            masks = env.unwrapped.action_masks()
            action, _ = result.agent.predict(obs, action_masks=masks)
            assert masks[int(action)]
            obs, _, terminated, truncated, _ = env.step(int(action))
            done = terminated or truncated


def test_unknown_kind_and_missing_grammar_are_user_errors(tmp_path):
    from agents.errors import AgentError

    with pytest.raises(AgentError, match="unknown gating agent"):
        train_gating("dqn", TTT, 64, 0, tmp_path)
    with pytest.raises(AgentError, match="needs a grammar"):
        train_gating("grammar-ppo", TTT, 64, 0, tmp_path)
