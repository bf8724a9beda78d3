"""GroupedVectorEnv: the same results as SyncVectorEnv, step by step; errors surface."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.errors import EnvError
from envs.vector import GroupedVectorEnv, make_grouped_vec


def _cartpole() -> gym.Env:
    return gym.make("CartPole-v1", max_episode_steps=15)


def _assert_infos_equal(got: dict[str, Any], want: dict[str, Any]) -> None:
    assert set(got) == set(want)
    for key, value in want.items():
        if isinstance(value, dict):
            _assert_infos_equal(got[key], value)
        elif value.dtype == object:
            for a, b in zip(got[key], value, strict=True):
                if isinstance(b, dict):
                    _assert_infos_equal(a, b)
                else:
                    np.testing.assert_array_equal(a, b)
        else:
            np.testing.assert_array_equal(got[key], value)


def _run_side_by_side(
    make: Any, n_envs: int, n_workers: int, mode: AutoresetMode, steps: int
) -> int:
    """Step a grouped and a sync vector env with the same actions; returns the episodes ended."""
    grouped = GroupedVectorEnv([make] * n_envs, num_workers=n_workers, autoreset_mode=mode)
    sync = gym.vector.SyncVectorEnv([make] * n_envs, autoreset_mode=mode)
    ended = 0
    try:
        obs_g, info_g = grouped.reset(seed=3)
        obs_s, info_s = sync.reset(seed=3)
        np.testing.assert_array_equal(obs_g, obs_s)
        _assert_infos_equal(info_g, info_s)
        rng = np.random.default_rng(0)
        for _ in range(steps):
            if "action_mask" in info_s:
                actions = np.array([rng.choice(np.flatnonzero(m)) for m in info_s["action_mask"]])
            else:
                actions = rng.integers(0, sync.single_action_space.n, n_envs)
            got = grouped.step(actions)
            want = sync.step(actions)
            for a, b in zip(got[:4], want[:4], strict=True):
                np.testing.assert_array_equal(a, b)
            _assert_infos_equal(got[4], want[4])
            info_s = want[4]
            ended += int(np.sum(want[2] | want[3]))
    finally:
        grouped.close()
        sync.close()
    return ended


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_grouped_matches_sync_vector_env_through_autoresets(mode: AutoresetMode) -> None:
    # 5 envs in 2 workers (groups of 3 and 2); 40 steps of CartPole cut at 15 steps: every env
    # ends at least twice, so the autoreset path is exercised.
    ended = _run_side_by_side(_cartpole, n_envs=5, n_workers=2, mode=mode, steps=40)
    assert ended >= 10


def test_grouped_matches_sync_on_the_toolbox_task() -> None:
    ended = _run_side_by_side(
        lambda: gym.make("MPGrammar/ToolboxAssembly-v0", max_primitives=4),
        n_envs=4,
        n_workers=2,
        mode=AutoresetMode.NEXT_STEP,
        steps=6,
    )
    assert ended >= 4  # each env is truncated after 4 primitives


def test_groups_split_the_envs_evenly_and_call_reaches_every_env() -> None:
    vec = make_grouped_vec("MPGrammar/TicTacToeTurn-v0", num_envs=3, num_workers=2)
    try:
        assert vec.num_workers == 2
        assert [len(g) for g in vec._groups] == [2, 1]
        vec.reset(seed=0)
        masks = vec.call("action_masks")
        assert len(masks) == 3
        names = vec.get_attr("primitive_names")
        assert names[0] == names[2] and "home" in names[0]
    finally:
        vec.close()
    assert vec.closed


def _broken() -> gym.Env:
    raise RuntimeError("this env cannot be built")


def test_a_failing_worker_raises_with_its_traceback() -> None:
    with pytest.raises(EnvError, match="cannot be built"):
        GroupedVectorEnv([_cartpole, _broken], num_workers=2)


def test_disabled_autoreset_refuses_to_step_an_ended_env() -> None:
    vec = GroupedVectorEnv(
        [_cartpole, _cartpole], num_workers=2, autoreset_mode=AutoresetMode.DISABLED
    )
    try:
        vec.reset(seed=0)
        with pytest.raises(EnvError, match="autoreset is disabled"):
            for _ in range(20):  # truncated at 15
                vec.step(np.zeros(2, dtype=np.int64))
    finally:
        vec.close()


@pytest.mark.parametrize(
    "fns, workers, message",
    [([], 1, "at least one"), ([_cartpole], 2, r"num_workers must be in 1\.\.1")],
)
def test_bad_arguments(fns: list, workers: int, message: str) -> None:
    with pytest.raises(EnvError, match=message):
        GroupedVectorEnv(fns, num_workers=workers)


def test_reset_rejects_a_wrong_number_of_seeds() -> None:
    vec = GroupedVectorEnv([_cartpole, _cartpole], num_workers=1)
    try:
        with pytest.raises(EnvError, match="2 envs"):
            vec.reset(seed=[1, 2, 3])
    finally:
        vec.close()


def _per_env_actions(rngs: list[np.random.Generator], n_actions: int, env_ids: Any) -> np.ndarray:
    return np.array([rngs[i].integers(n_actions) for i in env_ids])


def test_async_send_recv_gives_each_env_the_trajectory_of_a_sync_run() -> None:
    # Each env draws its actions from its own generator, so its trajectory cannot depend on the
    # order in which the workers answer: it must equal the SyncVectorEnv's, env by env.
    n_envs, steps = 5, 30
    sync = gym.vector.SyncVectorEnv([_cartpole] * n_envs)
    rngs = [np.random.default_rng(i) for i in range(n_envs)]
    obs, _ = sync.reset(seed=7)
    want: list[list[Any]] = [[(obs[i].tolist(), 0.0, False, False)] for i in range(n_envs)]
    for _ in range(steps):
        obs, reward, term, trunc, _ = sync.step(_per_env_actions(rngs, 2, range(n_envs)))
        for i in range(n_envs):
            want[i].append((obs[i].tolist(), reward[i], term[i], trunc[i]))
    sync.close()

    vec = GroupedVectorEnv([_cartpole] * n_envs, num_workers=2)
    rngs = [np.random.default_rng(i) for i in range(n_envs)]
    got: list[list[Any]] = [[] for _ in range(n_envs)]
    orders = []
    try:
        vec.async_reset(seed=7)
        while any(len(g) <= steps for g in got):
            obs, reward, term, trunc, info = vec.recv(batch_size=min(2, vec.num_pending))
            ids = info["env_id"]
            orders.append(ids.tolist())
            for row, i in enumerate(ids):
                got[i].append((obs[row].tolist(), reward[row], term[row], trunc[row]))
            more = [i for i in ids if len(got[i]) <= steps]
            if more:
                vec.send(_per_env_actions(rngs, 2, more), more)
        assert vec.num_pending == 0
    finally:
        vec.close()
    assert got == want
    assert len(orders) >= n_envs * (steps + 1) // 2


def test_async_misuse_is_refused() -> None:
    vec = GroupedVectorEnv([_cartpole] * 3, num_workers=2)
    try:
        with pytest.raises(EnvError, match="requests in flight"):
            vec.recv()
        vec.async_reset(seed=0)
        with pytest.raises(EnvError, match="already has a request"):
            vec.send(np.array([0]), [1])
        with pytest.raises(EnvError, match="pending"):
            vec.step(np.zeros(3, dtype=np.int64))
        with pytest.raises(EnvError, match="out of range"):
            vec.recv(3)
            vec.send(np.array([0]), [3])
        vec.send(np.array([0, 1]), [0, 2])
        _, _, _, _, info = vec.recv(2)
        assert sorted(info["env_id"].tolist()) == [0, 2]
        vec.send(np.array([1]), [1])
        vec.recv(1)
        vec.step(np.zeros(3, dtype=np.int64))  # nothing pending: the sync API works again
    finally:
        vec.close()
