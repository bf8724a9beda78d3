"""GroupedVecEnv: SB3's VecEnv API over the grouped workers, step for step like DummyVecEnv."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest
from sb3_contrib.common.maskable.utils import get_action_masks
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from agents.errors import AgentError
from agents.training import train_gating
from agents.vec_env import GroupedVecEnv, make_vec_env

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"
TOOLBOX = "MPGrammarTest/SymbolicToolbox-v0"


def _monitored(env_id):
    return lambda: Monitor(gym.make(env_id))


def _assert_infos_equal(got, want):
    assert got.keys() == want.keys()
    for key, value in want.items():
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(got[key], value)
        elif key == "episode":
            assert (got[key]["r"], got[key]["l"]) == (value["r"], value["l"])
        else:
            assert got[key] == value, key


@pytest.mark.parametrize("env_id", [TTT, TOOLBOX])
def test_steps_like_dummy_vec_env(env_id):
    # Feasible-random actions from the masks (seed 0), 5 envs in 2 workers, autoresets included.
    grouped = GroupedVecEnv([_monitored(env_id)] * 5, num_workers=2)
    dummy = DummyVecEnv([_monitored(env_id)] * 5)
    try:
        grouped.seed(7)
        dummy.seed(7)
        np.testing.assert_array_equal(grouped.reset(), dummy.reset())
        assert grouped.reset_infos == dummy.reset_infos
        rng = np.random.default_rng(0)
        ends = 0
        for _ in range(150):
            masks = get_action_masks(dummy)
            np.testing.assert_array_equal(get_action_masks(grouped), masks)
            actions = np.array([rng.choice(np.flatnonzero(m)) for m in masks])
            obs, rewards, dones, infos = grouped.step(actions)
            want_obs, want_rewards, want_dones, want_infos = dummy.step(actions)
            np.testing.assert_array_equal(obs, want_obs)
            np.testing.assert_array_equal(rewards, want_rewards)
            np.testing.assert_array_equal(dones, want_dones)
            for got, want in zip(infos, want_infos, strict=True):
                _assert_infos_equal(got, want)
            ends += int(dones.sum())
        assert ends > 5  # episodes ended (and were reset) along the way
    finally:
        grouped.close()
        dummy.close()


def test_remote_calls_honour_indices():
    vec = GroupedVecEnv([_monitored(TTT)] * 4, num_workers=2)
    try:
        assert vec.get_attr("max_primitives") == [10] * 4
        vec.set_attr("max_primitives", 3, indices=[1, 2])
        assert vec.get_attr("max_primitives") == [10, 3, 3, 10]
        assert vec.get_attr("max_primitives", indices=2) == [3]
        vec.reset()
        masks = vec.env_method("action_masks", indices=[0, 3])
        assert len(masks) == 2 and all(m.dtype == bool for m in masks)
        assert vec.env_is_wrapped(Monitor) == [True] * 4
        assert vec.env_is_wrapped(gym.wrappers.TimeLimit, indices=[0]) == [False]
        vec.set_options([{"a": 1}, {}, {}, {}])
        with pytest.raises(AgentError, match="same reset options"):
            vec.reset()
    finally:
        vec.close()


@pytest.mark.parametrize("backend", ["grouped", "subproc"])
def test_maskable_ppo_trains_on_several_envs(backend, tmp_path, languages):
    result = train_gating(
        "maskable-ppo",
        TTT,
        256,
        seed=0,
        out_dir=tmp_path,
        eval_every=128,
        eval_episodes=3,
        language=languages[TTT],
        tensorboard=False,
        n_envs=4,
        vec_env=backend,
    )
    # 128 // 4 = 32 steps per env per rollout: two rollouts of 128 transitions.
    assert result.agent.model.n_steps == 32 and result.agent.model.n_envs == 4
    assert result.env_steps == 256 and result.physics_steps == 100 * 256
    with (tmp_path / "learning_curve.csv").open() as handle:
        assert [int(r["env_steps"]) for r in csv.DictReader(handle)] == [0, 128, 256]


def test_unknown_backend_and_user_errors_before_the_workers(tmp_path):
    with pytest.raises(AgentError, match="unknown vec env backend"):
        make_vec_env(_monitored(TTT), 2, backend="ray")
    with pytest.raises(AgentError, match="needs a grammar"):
        train_gating("grammar-ppo", TTT, 64, 0, tmp_path, n_envs=2)
