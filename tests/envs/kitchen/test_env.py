"""``MPGrammar/KitchenPrimitives-v0`` (check_env, pickling, docs: tests/envs/test_registry.py)."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.errors import EnvError
from envs.kitchen.logic import SUBTASKS, task_sequence, valid_sequences

ENV_ID = "MPGrammar/KitchenPrimitives-v0"


@pytest.fixture(scope="module")
def env() -> gym.Env:
    made = gym.make(ENV_ID).unwrapped
    yield made
    made.close()


def _run(env: gym.Env, sequence: tuple[str, ...]) -> list[tuple[float, bool, bool, dict]]:
    names = env.primitive_names
    return [env.step(names.index(name))[1:] for name in sequence]


def test_reset_draws_the_task_set_from_the_seed(env: gym.Env) -> None:
    drawn = []
    for seed in (0, 1, 0):
        obs, info = env.reset(seed=seed)
        assert len(info["tasks"]) == 4 and set(info["tasks"]) <= set(SUBTASKS)
        flags = obs[env.layout["tasks"]]
        assert [s for s, flag in zip(SUBTASKS, flags, strict=True) if flag] == list(info["tasks"])
        drawn.append(info["tasks"])
    assert drawn[0] == drawn[2]
    sets = {env.reset(seed=seed)[1]["tasks"] for seed in range(20)}
    assert len(sets) > 5
    _, info = env.reset(seed=0, options={"tasks": ["kettle"]})
    assert info["tasks"] == ("kettle",)
    mask = info["action_mask"]
    assert [n for n, ok in zip(env.primitive_names, mask, strict=True) if ok] == ["reach_kettle"]


def test_arguments_are_checked() -> None:
    with pytest.raises(EnvError, match="unknown kitchen subtasks"):
        gym.make(ENV_ID, tasks=["oven"])
    with pytest.raises(EnvError, match="n_tasks"):
        gym.make(ENV_ID, n_tasks=8)
    fixed = gym.make(ENV_ID, tasks=["light switch", "microwave"]).unwrapped
    assert fixed.tasks == ("microwave", "light switch") and fixed.max_primitives == 12
    assert set(fixed.valid_sequences()) == set(valid_sequences(tasks=fixed.tasks))
    assert len(gym.make(ENV_ID).unwrapped.valid_sequences()) == 632


def test_infeasible_primitive_is_a_counted_no_op(env: gym.Env) -> None:
    env.reset(seed=0, options={"tasks": ["microwave"]})
    before = env.data.qpos.copy()
    _, reward, terminated, truncated, info = env.step(env.primitive_names.index("open"))
    assert not info["feasible"] and info["physics_steps"] == 0 and reward == 0.0
    assert not (terminated or truncated)
    np.testing.assert_array_equal(env.data.qpos, before)


@pytest.mark.slow
def test_demonstrated_sequence_completes_through_the_shipped_library(env: gym.Env) -> None:
    tasks = ("light switch", "microwave")
    env.reset(seed=0, options={"tasks": list(tasks)})
    steps = _run(env, task_sequence(tasks))
    rewards = [reward for reward, *_ in steps]
    assert all(info["feasible"] for *_, info in steps)
    assert sum(rewards) == 2.0 and rewards[2] == rewards[7] == 1.0  # at the subtasks' motions
    *_, (reward, terminated, truncated, info) = steps
    assert terminated and not truncated and info["is_success"]
    assert set(info["episode_task_completions"]) >= set(tasks)
    assert info["tasks_to_complete"] == ()
    assert info["physics_steps"] % 40 == 0 and info["physics_steps"] > 0


@pytest.mark.slow
def test_the_open_hinge_door_blocks_the_slide_door(env: gym.Env) -> None:
    env.reset(seed=0, options={"tasks": ["slide cabinet", "hinge cabinet"]})
    steps = _run(env, task_sequence(("hinge cabinet",)))
    reward, terminated, truncated, info = steps[-1]
    assert "hinge cabinet" in info["episode_task_completions"]
    assert terminated and not info["is_success"] and info["reason"] == "blocked"
    assert info["action_mask"].sum() == 0  # home, open, the only subtask left blocked


# A partial of gym.make pickles by reference, and "envs:" makes a spawned worker import envs.
_make_kitchen = functools.partial(gym.make, "envs:" + ENV_ID, tasks=["light switch"])


@pytest.mark.slow
def test_async_vector_env_matches_one_process() -> None:
    sequence = ("reach_light", "close")
    single = _make_kitchen().unwrapped
    expected = []
    for seed in (3, 4):
        trajectory = [single.reset(seed=seed)[0]]
        trajectory += [single.step(single.primitive_names.index(n))[0] for n in sequence]
        expected.append(np.stack(trajectory))
    vec = gym.vector.AsyncVectorEnv([_make_kitchen, _make_kitchen])
    try:
        got = [vec.reset(seed=[3, 4])[0]]
        for name in sequence:
            action = single.primitive_names.index(name)
            got.append(vec.step(np.array([action, action]))[0])
    finally:
        vec.close()
    np.testing.assert_array_equal(np.stack(got), np.stack(expected, axis=1))
