"""The registered tasks in physics: demonstrated and invalid sequences, robustness, determinism.

Success rates are measured over the seeds 0..19 of ``reset``; the demonstrated sequences must
succeed in >= 95% of them (>= 19 of 20), the invalid ones in none.
"""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.toolbox.logic import VALID_ORDERS as TOOLBOX_VALID_ORDERS
from grammar.demos import read_demos

TICTACTOE_DATA = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data"
TOOLBOX_DATA = Path(__file__).resolve().parents[2] / "envs" / "toolbox" / "data"
TICTACTOE = "MPGrammar/TicTacToeTurn-v0"
TOOLBOX = "MPGrammar/ToolboxAssembly-v0"
ENV_IDS = (TICTACTOE, TOOLBOX)
SEEDS = range(20)
MIN_SUCCESSES = 19  # >= 95% of 20 seeds


def _unit(kind: str) -> tuple[str, ...]:
    k = kind[0].upper()
    return {
        "B": ("take_board", "close_board", "give_board", "open_board", "home"),
        "S": ("take_screw", "close_screw", "give_screw", "open_screw", "home"),
    }[k]


def _order(letters: str) -> tuple[str, ...]:
    return tuple(name for letter in letters for name in _unit(letter))


DEMONSTRATED = {
    TICTACTOE: sorted(set(read_demos(TICTACTOE_DATA / "tictactoe.demos"))),
    TOOLBOX: sorted(set(read_demos(TOOLBOX_DATA / "toolbox.demos"))),
}
INVALID = {
    TICTACTOE: [
        ("home", "pick_near", "close", "place_left", "open"),  # home first
        ("home", "pick_far", "close", "place_right", "open"),
        ("place_left", "pick_near", "close", "open", "home"),  # placing before picking
        ("close", "pick_far", "place_right", "open", "home"),  # closing before picking
        ("pick_near", "place_left", "close", "open", "home"),  # placing before grasping
    ],
    TOOLBOX: [
        _order("SSBBSBSB"),  # screws in a wrong order: two screws first
        _order("BSSBSBSB"),
        _order("BBBSSSSB"),
        # giving before taking, every item
        tuple(n for letter in "BSBSBSBS" for n in np.roll(_unit(letter), 2)),
    ],
}


def _run(env: gym.Env, sequence: tuple[str, ...], seed: int) -> tuple[bool, float, dict]:
    names = env.unwrapped.primitive_names
    env.reset(seed=seed)
    total, info = 0.0, {}
    for name in sequence:
        _, reward, terminated, truncated, info = env.step(names.index(name))
        total += reward
        assert "sim_error" not in info, info
        if terminated or truncated:
            break
    return bool(info.get("is_success", False)), total, info


def test_demonstrations_are_the_valid_orders() -> None:
    assert DEMONSTRATED[TOOLBOX] == sorted(
        _order("".join(k[0].upper() for k in o)) for o in TOOLBOX_VALID_ORDERS
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("env_id", "sequence"),
    [(env_id, seq) for env_id in ENV_IDS for seq in DEMONSTRATED[env_id]],
    ids=lambda value: value if isinstance(value, str) else " ".join(value)[:40],
)
def test_demonstrated_sequence_succeeds_from_reset(env_id: str, sequence: tuple[str, ...]) -> None:
    env = gym.make(env_id)
    results = [_run(env, sequence, seed) for seed in SEEDS]
    successes = sum(success for success, _, _ in results)
    assert successes >= MIN_SUCCESSES, [info.get("reason") for _, _, info in results]
    for success, total, _ in results:
        if success:  # a valid tic-tac-toe turn or a full assembly returns exactly 1
            assert total == pytest.approx(1.0)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("env_id", "sequence"),
    [(env_id, seq) for env_id in ENV_IDS for seq in INVALID[env_id]],
    ids=lambda value: value if isinstance(value, str) else " ".join(value)[:40],
)
def test_invalid_sequence_never_succeeds(env_id: str, sequence: tuple[str, ...]) -> None:
    env = gym.make(env_id)
    for seed in range(5):
        success, total, _ = _run(env, sequence, seed)
        assert not success
        assert total < 1.0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_infeasible_primitive_is_a_counted_no_op(env_id: str) -> None:
    env = gym.make(env_id, max_primitives=3).unwrapped
    env.reset(seed=0)
    mask = env.action_masks()
    action = int(np.flatnonzero(~mask)[0])
    qpos, time = env.data.qpos.copy(), env.data.time
    for step in range(3):
        obs, reward, terminated, truncated, info = env.step(action)
        assert not info["feasible"] and info["physics_steps"] == 0 and reward == 0.0
        assert truncated == (step == 2) and not terminated
    np.testing.assert_array_equal(env.data.qpos, qpos)
    assert env.data.time == time
    assert obs[env.layout["progress"]] == pytest.approx(1.0)


def test_unstable_simulation_truncates_with_sim_error() -> None:
    env = gym.make(TICTACTOE).unwrapped
    env.reset(seed=0)
    dof = env.model.jnt_dofadr[env.model.body("stone_near").jntadr[0]]
    env.data.qvel[dof : dof + 3] = 1e12  # a blow-up, as a bad contact would cause
    obs, reward, terminated, truncated, info = env.step(env.primitive_names.index("home"))
    assert truncated and not terminated and reward == 0.0
    assert "sim_error" in info and not info["is_success"]
    assert env.observation_space.contains(obs)
    env.reset(seed=0)  # reset recovers
    _, _, _, truncated, info = env.step(env.primitive_names.index("home"))
    assert "sim_error" not in info and not truncated


def _rss_bytes() -> int:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * 4096


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_random_and_masked_out_actions_are_safe(env_id: str) -> None:
    """2,000 steps, half uniformly random, half an action the mask forbids (seed 0).

    Memory bounds, measured between step 200 and step 2,000: Python heap (tracemalloc) grows by
    < 1 MB, resident set size by < 32 MB.
    """
    env = gym.make(env_id).unwrapped
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    tracemalloc.start()
    heap = rss = 0
    try:
        for step in range(2000):
            if step == 200:
                heap, rss = tracemalloc.get_traced_memory()[0], _rss_bytes()
            forbidden = np.flatnonzero(~env.action_masks())
            if step % 2 and forbidden.size:
                action = int(rng.choice(forbidden))
            else:
                action = int(rng.integers(env.action_space.n))
            obs, reward, terminated, truncated, info = env.step(action)
            assert "sim_error" not in info, (step, info)
            assert np.isfinite(obs).all() and np.isfinite(reward)
            assert env.observation_space.contains(obs)
            if terminated or truncated:
                env.reset()
        heap_growth = tracemalloc.get_traced_memory()[0] - heap
    finally:
        tracemalloc.stop()
    assert sum(w.number for w in env.data.warning) == 0
    assert heap_growth < 1_000_000
    assert _rss_bytes() - rss < 32 * 2**20


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_and_actions_give_identical_episodes(env_id: str) -> None:
    actions = np.random.default_rng(1).integers(len(DEMONSTRATED[env_id][0]), size=12)
    sequence = DEMONSTRATED[env_id][0]

    def episode(env: gym.Env, seed: int) -> tuple[list[np.ndarray], list[float]]:
        names = env.unwrapped.primitive_names
        obs, _ = env.reset(seed=seed)
        observations, rewards = [obs], []
        for i in actions[:6]:
            obs, reward, terminated, truncated, _ = env.step(names.index(sequence[i]))
            observations.append(obs)
            rewards.append(reward)
            if terminated or truncated:
                break
        return observations, rewards

    first, second = gym.make(env_id), gym.make(env_id)
    obs_a, rewards_a = episode(first, 7)
    episode(second, 3)  # another episode first: reset(seed) must not depend on history
    obs_b, rewards_b = episode(second, 7)
    assert rewards_a == rewards_b and len(obs_a) == len(obs_b)
    for a, b in zip(obs_a, obs_b, strict=True):
        np.testing.assert_array_equal(a, b)
    obs_c, _ = episode(first, 8)
    assert not np.array_equal(obs_a[0], obs_c[0])  # the seed does change the start state
