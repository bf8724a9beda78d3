"""Behaviour cloning: the demonstrations' pairs, cloning them, masks, save and load."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from agents.bc import BCAgent, BCSettings, build_bc, demonstration_pairs
from agents.errors import AgentError
from agents.evaluation import evaluate_agent
from agents.language import rollout_language

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"
TOOLBOX = "MPGrammarTest/SymbolicToolbox-v0"
NEAR_LEFT = ("pick_near", "close", "place_left", "open", "home")
FAST = BCSettings(epochs=100)


def test_pairs_are_the_observations_before_each_primitive():
    env = gym.make(TTT)
    names = env.unwrapped.primitive_names
    pairs = demonstration_pairs([NEAR_LEFT, NEAR_LEFT[:3]], env, seed=0)
    assert pairs.actions.tolist() == [names.index(n) for n in NEAR_LEFT + NEAR_LEFT[:3]]
    reset_obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(pairs.observations[0], reset_obs)  # before the first step
    np.testing.assert_array_equal(pairs.observations[5], reset_obs)  # the second reset
    # The symbolic observation one-hot encodes the previous primitive.
    assert pairs.observations[1][names.index("pick_near")] == 1.0
    assert pairs.observations[4][names.index("open")] == 1.0
    assert (pairs.env_steps, pairs.physics_steps) == (8, 800)


def test_collection_stops_when_the_episode_ends(languages):
    # The toolbox ends when the eighth item is handed over, before each order's last home.
    env = gym.make(TOOLBOX)
    demos = sorted(languages[TOOLBOX])
    pairs = demonstration_pairs(demos, env, seed=0)
    assert len(pairs.actions) == sum(len(d) - 1 for d in demos)


@pytest.mark.parametrize("demos", [[NEAR_LEFT], "all four turns"])
def test_clones_the_demonstrated_turn_on_symbolic_tictactoe(demos, languages):
    env = gym.make(TTT)
    demos = sorted(languages[TTT]) if demos == "all four turns" else demos
    agent = build_bc(demos, env, seed=0, settings=FAST)
    language = rollout_language(agent, env, 10, seed=100, deterministic=True)
    assert set(language) <= set(demos)
    if len(demos) == 1:
        assert language == {NEAR_LEFT: 1.0}
    assert evaluate_agent(agent, env, 10, seed=100, deterministic=True).success_rate == 1.0


def test_masked_logits_get_no_probability():
    env = gym.make(TTT)
    agent = build_bc([NEAR_LEFT], env, seed=0, settings=FAST)
    obs, _ = env.reset(seed=0)
    mask = np.array([name != "pick_near" for name in env.unwrapped.primitive_names])
    probs = agent.action_probabilities(obs, mask[None])[0]
    assert probs[~mask].sum() == 0.0 and probs.sum() == pytest.approx(1.0)
    # Unmasked, the cloned policy puts nearly everything on the demonstrated pick_near.
    assert agent.action_probabilities(obs)[0][0] > 0.9
    rng = np.random.default_rng(5)
    state = None
    for step in range(300):
        masks = rng.random((4, 7)) < 0.4
        masks[np.arange(4), rng.integers(7, size=4)] = True
        obs_batch = np.stack([obs] * 4)
        actions, state = agent.predict(obs_batch, state, np.full(4, step == 0), False, masks)
        assert masks[np.arange(4), actions].all()
    assert len(state[0].history) == 300


def test_same_seed_same_policy_and_global_torch_rng_untouched():
    env = gym.make(TTT)
    torch.manual_seed(123)
    before = torch.rand(1)
    torch.manual_seed(123)
    first = build_bc([NEAR_LEFT], env, seed=4, settings=BCSettings(epochs=5))
    assert torch.equal(torch.rand(1), before)  # the run forked torch's generator
    second = build_bc([NEAR_LEFT], env, seed=4, settings=BCSettings(epochs=5))
    for a, b in zip(first.policy.parameters(), second.policy.parameters(), strict=True):
        assert torch.equal(a, b)


def test_save_load_round_trip(tmp_path):
    env = gym.make(TTT)
    agent = build_bc([NEAR_LEFT], env, seed=0, settings=BCSettings(epochs=5, net_arch=(16,)))
    agent.save(tmp_path / "bc")
    state_dict = torch.load(tmp_path / "bc" / "policy.pt", weights_only=True)
    assert all(isinstance(v, torch.Tensor) for v in state_dict.values())
    loaded = BCAgent.load(tmp_path / "bc", rng=np.random.default_rng(0))
    assert loaded.net_arch == (16,) and loaded.collection == agent.collection
    obs = np.stack([env.reset(seed=s)[0] for s in range(3)])
    np.testing.assert_allclose(loaded.action_probabilities(obs), agent.action_probabilities(obs))
    (tmp_path / "bc" / "policy.pt").write_bytes(b"not a torch file")
    with pytest.raises(AgentError, match="policy.pt: not a readable policy weights file"):
        BCAgent.load(tmp_path / "bc")
