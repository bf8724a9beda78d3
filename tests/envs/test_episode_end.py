"""Every registration carries its task's ``max_episode_steps`` and ``gym.make``'s ``TimeLimit``
changes neither when nor how an episode ends: each registered env, as ``gym.make`` wraps it,
steps exactly like the bare env class (same step, flags, reward, observation and info), truncating
at the limit and terminating at the limit."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.episode_end import EnvEpisodeEnd
from envs.errors import EnvError
from envs.registry import SYMBOLIC_SUFFIX, load_entry_point, task_for_env

ENV_IDS = sorted(env_id for env_id in gym.registry if env_id.startswith("MPGrammar/"))
TWIN_IDS = [env_id for env_id in ENV_IDS if SYMBOLIC_SUFFIX in env_id]
V0_PHYSICS_IDS = [
    "MPGrammar/TicTacToeTurn-v0",
    "MPGrammar/ToolboxAssembly-v0",
    "MPGrammar/KitchenPrimitives-v0",
]


def _bare(env_id: str, **kwargs: Any) -> gym.Env:
    """The env class itself, no wrapper: the episode as the env ends it."""
    spec = gym.spec(env_id)
    assert isinstance(spec.entry_point, str)
    return load_entry_point(spec.entry_point)(**{**spec.kwargs, **kwargs})


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray | list | tuple):
        return np.array_equal(np.asarray(a), np.asarray(b))
    return bool(a == b)


def _run(env: gym.Env, actions: list[int], seed: int = 0) -> list[tuple[Any, ...]]:
    """Every step's (obs, reward, terminated, truncated, info) until the episode ends."""
    env.reset(seed=seed)
    steps = []
    for action in actions:
        step = env.step(action)
        steps.append(step)
        if step[2] or step[3]:
            break
    return steps


def _no_op(env_id: str) -> int:
    """An action infeasible after reset (a counted no-op, which keeps it infeasible)."""
    bare = _bare(env_id)
    bare.reset(seed=0)
    mask = bare.action_masks()
    bare.close()
    return int(np.flatnonzero(~mask)[0])


def _assert_same_episode(env_id: str, actions: list[int], **kwargs: Any) -> list[tuple]:
    wrapped = gym.make(env_id, **kwargs)
    bare = _bare(env_id, **{k: v for k, v in kwargs.items() if k != "max_episode_steps"})
    try:
        ours, theirs = _run(wrapped, actions), _run(bare, actions)
    finally:
        wrapped.close()
        bare.close()
    assert len(ours) == len(theirs)
    for step, (mine, own) in enumerate(zip(ours, theirs, strict=True)):
        assert mine[1:4] == own[1:4], (env_id, step)
        assert _same(mine[0], own[0]) and _same(mine[4], own[4]), (env_id, step)
    return ours


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_registered_limit_is_the_tasks_and_the_envs_own(env_id: str) -> None:
    task = task_for_env(env_id)
    assert task is not None
    assert gym.spec(env_id).max_episode_steps == task.max_episode_steps
    env = gym.make(env_id)
    assert env.spec is not None and env.spec.max_episode_steps == task.max_episode_steps
    assert env.unwrapped.max_primitives == task.max_episode_steps
    assert isinstance(env, EnvEpisodeEnd) and isinstance(env.env, gym.wrappers.TimeLimit)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_truncation_at_the_limit_is_the_envs_own(env_id: str) -> None:
    limit = gym.spec(env_id).max_episode_steps
    assert limit is not None
    steps = _assert_same_episode(env_id, [_no_op(env_id)] * (limit + 3))
    assert len(steps) == limit
    assert [s[3] for s in steps] == [False] * (limit - 1) + [True]
    assert not any(s[2] for s in steps)


def _terminating(env_id: str, no_op: int) -> list[int]:
    """No-ops, then a sequence of the task's language that terminates the episode exactly at the
    limit (found on the bare env: the primitives of a sequence up to the one that ends the
    episode, after as many no-ops as leave them the last steps)."""
    limit = gym.spec(env_id).max_episode_steps
    assert limit is not None
    bare = _bare(env_id)
    names = bare.primitive_names
    try:
        for sequence in bare.valid_sequences():
            ending = _run(bare, [names.index(n) for n in sequence])
            if not ending[-1][2]:
                continue
            actions = [no_op] * (limit - len(ending)) + [names.index(n) for n in sequence]
            steps = _run(bare, actions)
            if len(steps) == limit and steps[-1][2]:
                return actions[:limit]
    finally:
        bare.close()
    raise AssertionError(f"{env_id}: no sequence of its language terminates from reset seed 0")


def _assert_terminates_at_the_limit(env_id: str) -> None:
    actions = _terminating(env_id, _no_op(env_id))
    steps = _assert_same_episode(env_id, actions)
    # TimeLimit alone would report this step truncated too
    assert (steps[-1][2], steps[-1][3]) == (True, False)


@pytest.mark.parametrize("env_id", TWIN_IDS)
def test_a_twin_episode_terminating_at_the_limit_is_not_truncated(env_id: str) -> None:
    _assert_terminates_at_the_limit(env_id)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", V0_PHYSICS_IDS)
def test_a_physics_episode_terminating_at_the_limit_is_not_truncated(env_id: str) -> None:
    _assert_terminates_at_the_limit(env_id)


@pytest.mark.parametrize("env_id", TWIN_IDS)
def test_a_limit_other_than_the_registered_one(env_id: str) -> None:
    limit = gym.spec(env_id).max_episode_steps
    assert limit is not None
    no_op = _no_op(env_id)
    # the env's own limit raised: refused unless gym.make's is raised with it
    with pytest.raises(EnvError, match=f"max_episode_steps={limit + 2} to let them run"):
        gym.make(env_id, max_primitives=limit + 2)
    with pytest.raises(EnvError, match=f"give max_primitives={limit - 1} to end them sooner"):
        gym.make(env_id, max_episode_steps=limit - 1)
    longer = {"max_primitives": limit + 2, "max_episode_steps": limit + 2}
    assert len(_assert_same_episode(env_id, [no_op] * (limit + 5), **longer)) == limit + 2
    shorter = _assert_same_episode(env_id, [no_op] * limit, max_primitives=3)
    assert len(shorter) == 3 and shorter[-1][3]
    # without a TimeLimit at all, as before: the env's own end
    assert len(_assert_same_episode(env_id, [no_op] * (limit + 1), max_episode_steps=-1)) == limit
