"""Each task's symbolic observation encoding: the twins' observations are the recorded ones,
and the physics envs' symbolic entries are the encoding of the facts they read.

``data/twin_observations.npz`` holds, per twin, the observations the twins gave before their
encoding became one function shared with physics (recorded at commit 4180e53), over fixed reset
seeds and action sequences: valid sequences and a seeded random policy that picks a feasible
primitive 4 times in 5 and any primitive otherwise. It is a regression record: regenerate it
(``python -m tests.envs.test_observation_encoding`` from the repository root) only for an
observation that is meant to change.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from numpy.typing import NDArray

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.kitchen import observation as kitchen_observation
from envs.kitchen.logic import task_sequence, valid_orders
from envs.registry import get_task, tasks
from envs.tictactoe import observation as tictactoe_observation
from envs.tictactoe.logic import CELLS, SOURCES, turn
from envs.toolbox import observation as toolbox_observation

GOLDEN = Path(__file__).parent / "data" / "twin_observations.npz"
TWINS = {task.name: task.twin_env_id for task in tasks().values() if task.twin_env_id}
VALID_EPISODES = 3
RANDOM_EPISODES = 6
FEASIBLE_PROBABILITY = 0.8


def _valid_sequence(task: str, seed: int, info: dict) -> tuple[str, ...]:
    """A valid sequence for the situation ``reset(seed=seed)`` gave (``info``)."""
    if task == "tictactoe-v1":
        free = [c for c in CELLS if c not in info["taken"]]
        return turn(info["stocked"][seed % len(info["stocked"])], free[seed % len(free)])
    if task == "kitchen":
        orders = valid_orders(info["tasks"])
        return task_sequence(orders[seed % len(orders)])
    demonstrations = get_task(task).demonstrations
    return demonstrations[seed % len(demonstrations)]


def _record_episode(
    env: gym.Env, task: str, seed: int, valid: bool
) -> tuple[list[int], list[NDArray[np.float64]]]:
    """(actions, observations) of one episode of the twin ``env``: a valid sequence, or the
    random policy seeded with ``seed``."""
    base = env.unwrapped
    obs, info = env.reset(seed=seed)
    observations, actions = [obs], []
    sequence = _valid_sequence(task, seed, info) if valid else ()
    rng = np.random.default_rng([seed, len(task)])
    for step in range(base.max_primitives):
        if valid:
            if step == len(sequence):
                break
            action = base.primitive_names.index(sequence[step])
        elif rng.random() < FEASIBLE_PROBABILITY:
            action = int(rng.choice(np.flatnonzero(base.action_masks())))
        else:
            action = int(rng.integers(base.action_space.n))
        obs, _, terminated, truncated, _ = env.step(action)
        actions.append(action)
        observations.append(obs)
        if terminated or truncated:
            break
    return actions, observations


def record_golden(path: Path) -> None:
    """Write the twins' observations over the fixed episodes to ``path`` (npz)."""
    arrays: dict[str, NDArray] = {}
    for task, twin_id in sorted(TWINS.items()):
        env = gym.make(twin_id)
        episodes = [(seed, True) for seed in range(VALID_EPISODES)]
        episodes += [(seed, False) for seed in range(RANDOM_EPISODES)]
        seeds, lengths, all_actions, all_observations = [], [], [], []
        for seed, valid in episodes:
            actions, observations = _record_episode(env, task, seed, valid)
            seeds.append(seed)
            lengths.append(len(actions))
            all_actions += actions
            all_observations += observations
        arrays[f"{task}__seeds"] = np.array(seeds)
        arrays[f"{task}__lengths"] = np.array(lengths)
        arrays[f"{task}__actions"] = np.array(all_actions)
        arrays[f"{task}__observations"] = np.array(all_observations)
    path.parent.mkdir(exist_ok=True)
    np.savez_compressed(path, **arrays)


def _golden_episodes(task: str) -> list[tuple[int, NDArray, NDArray]]:
    """(reset seed, actions, observations) of the recorded episodes of ``task``'s twin."""
    golden = np.load(GOLDEN)
    actions, observations = golden[f"{task}__actions"], golden[f"{task}__observations"]
    lengths = golden[f"{task}__lengths"]
    action_starts = np.concatenate([[0], np.cumsum(lengths)])
    obs_starts = np.concatenate([[0], np.cumsum(lengths + 1)])  # the reset's, then each step's
    return [
        (
            int(seed),
            actions[action_starts[i] : action_starts[i + 1]],
            observations[obs_starts[i] : obs_starts[i + 1]],
        )
        for i, seed in enumerate(golden[f"{task}__seeds"])
    ]


@pytest.mark.parametrize("task", sorted(TWINS))
def test_twin_observations_are_the_recorded_ones(task: str) -> None:
    env = gym.make(TWINS[task])
    episodes = _golden_episodes(task)
    assert len(episodes) == VALID_EPISODES + RANDOM_EPISODES
    for seed, actions, recorded in episodes:
        observations = [env.reset(seed=seed)[0]]
        observations += [env.step(int(action))[0] for action in actions]
        np.testing.assert_array_equal(np.array(observations), recorded, err_msg=f"seed {seed}")


def _facts(task: str, env: gym.Env) -> dict:
    """The symbolic facts the physics env ``env`` reads from the simulation now, as the
    arguments of its task's encoding."""
    base, scene = env.unwrapped, env.unwrapped.scene
    if task == "tictactoe":
        cells = [base._cell(i) for i in range(len(scene.objects))]
        return {"held": scene.held_object(), "cells": cells}
    if task == "tictactoe-v1":
        stocked = [s for s in SOURCES if scene.stone_at_source(s) is not None]
        cells = [scene.stone_cell(stone) for stone in scene.objects]
        return {"held": scene.held_object(), "stocked": stocked, "cells": cells}
    if task == "kitchen":
        return {"place": scene.hand().place, "tasks": base.tasks, "completed": scene.completed()}
    return {"held": base._held_kind(), "handed": scene.handed, "supply": base._supply()}


ENCODINGS = {
    "tictactoe": tictactoe_observation.encode_symbolic,
    "tictactoe-v1": tictactoe_observation.encode_symbolic_v1,
    "toolbox": toolbox_observation.encode_symbolic,
    "toolbox-v1": toolbox_observation.encode_symbolic,
    "kitchen": kitchen_observation.encode_symbolic,
}
#: Symbolic fields that are not the task's encoding: the commanded gripper opening (read from
#: the actuators in physics) and the episode's fields (``PrimitiveEpisode._episode_obs``).
NOT_ENCODED = ("gripper_command", "previous_primitive", "progress")


@pytest.mark.parametrize("task", sorted(TWINS))
def test_physics_symbolic_entries_are_the_task_encoding(task: str) -> None:
    """Over a valid and a random recorded episode replayed in physics, each observation's
    symbolic entries (the twin's ``symbolic_fields`` but the hand's and the episode's) are the
    task's encoding of the facts the env reads, and the encoding writes nothing else."""
    env = gym.make(get_task(task).env_id)
    layout = env.unwrapped.layout
    fields = [f for f in gym.make(TWINS[task]).unwrapped.symbolic_fields if f not in NOT_ENCODED]
    encoded = np.zeros(layout.size, dtype=bool)
    for field in fields:
        encoded[layout[field]] = True
    episodes = _golden_episodes(task)
    try:
        for seed, actions, _ in (episodes[0], episodes[VALID_EPISODES]):
            obs, _ = env.reset(seed=seed)
            for action in (None, *actions):
                if action is not None:
                    obs, _, terminated, truncated, _ = env.step(int(action))
                encoding = ENCODINGS[task](layout, **_facts(task, env))
                np.testing.assert_array_equal(obs[encoded], encoding[encoded])
                assert not encoding[~encoded].any()
                if action is not None and (terminated or truncated):
                    break
    finally:
        env.close()


if __name__ == "__main__":
    record_golden(GOLDEN)
