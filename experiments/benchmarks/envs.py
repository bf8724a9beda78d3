"""Env benchmark: primitive steps per second, env.step over raw mj_step, 2-process vector env.

In one run, for each registered ``MPGrammar/`` task:

* **steps/s**: ``env.step`` calls per second while executing the task's demonstrated sequences
  (cycled, from seeded resets), and physics steps per primitive;
* **step / raw physics**: the total ``env.step`` time over the time of the same physics alone:
  before every step the physics state is copied, and after it the exact control rows the
  executor used are replayed from that copy on a scratch ``MjData``, timing only the
  ``mujoco.mj_step(model, data, nstep=5)`` calls (target <= 1.15);
* **2-process speed-up**: physics steps per second of ``gymnasium.vector.AsyncVectorEnv`` with
  2 workers against one env in this process, both under the same feasible-random policy
  (actions drawn uniformly from ``action_masks()``, seed 0), best of 3 alternating runs each
  (target >= 1.7 on 2 free cores). Primitives last 160-570 physics steps, so in a synchronous
  vector env the worker with the shorter primitive waits for the other; beside it, the same
  measure with both workers executing the demonstrated sequences in lock step (seeds differ),
  which shows the parallel capacity without that imbalance.

Wall clock with ``time.perf_counter``; the load average is printed beside the table, since other
processes on the machine share the cores. Run: ``python -m experiments.benchmarks.envs`` or
``mpgrammar bench envs``.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import envs  # noqa: F401 - registers the MPGrammar IDs
from grammar.demos import read_demos

DATA = Path(__file__).resolve().parents[1] / "data"
DEMOS = {
    "MPGrammar/TicTacToeTurn-v0": DATA / "tictactoe.demos",
    "MPGrammar/ToolboxAssembly-v0": DATA / "toolbox.demos",
}


@dataclass(frozen=True)
class Row:
    env_id: str
    primitives: int
    steps_per_s: float
    physics_steps_per_primitive: float
    step_over_raw: float
    vector_speedup: float
    lockstep_speedup: float


def _demonstrated_actions(env_id: str, n_primitives: int) -> list[tuple[int | None, int]]:
    """``(seed or None, action)`` pairs: demonstrated sequences cycled, a seed at each start."""
    names = gym.spec(env_id).make().unwrapped.primitive_names
    sequences = sorted(set(read_demos(DEMOS[env_id])))
    plan: list[tuple[int | None, int]] = []
    episode = 0
    while len(plan) < n_primitives:
        for i, name in enumerate(sequences[episode % len(sequences)]):
            plan.append((episode if i == 0 else None, names.index(name)))
        episode += 1
    return plan[:n_primitives]


def step_over_raw(env_id: str, n_primitives: int) -> tuple[float, float, float]:
    """(env steps per s, physics steps per primitive, env.step time / raw mj_step time)."""
    from envs.executor import plan_primitive

    env = gym.make(env_id).unwrapped
    model, data = env.model, env.data
    scratch = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, spec))
    step_time = raw_time = 0.0
    physics_steps = 0
    for seed, action in _demonstrated_actions(env_id, n_primitives):
        if seed is not None:
            env.reset(seed=seed)
        mujoco.mj_getState(model, data, state, spec)
        feasible = env.action_masks()[action]
        # Planning reads the state only; the rows are those the step is about to execute.
        rows = plan_primitive(env.scene, env._primitives[action]) if feasible else None
        start = time.perf_counter()
        _, _, _, _, info = env.step(action)
        step_time += time.perf_counter() - start
        physics_steps += info["physics_steps"]
        if rows is None:
            continue
        # Replay the same control rows from the same state: the physics alone.
        mujoco.mj_setState(model, scratch, state, spec)
        ctrl = scratch.ctrl
        for row in rows:
            ctrl[:] = row
            start = time.perf_counter()
            mujoco.mj_step(model, scratch, nstep=5)
            raw_time += time.perf_counter() - start
    return n_primitives / step_time, physics_steps / n_primitives, step_time / raw_time


def _masked_random(mask: np.ndarray, rng: np.random.Generator) -> int:
    return int(rng.choice(np.flatnonzero(mask)))


def single_physics_rate(env_id: str, n_primitives: int) -> float:
    """Physics steps per second of one env in this process, feasible-random policy."""
    env = gym.make(env_id).unwrapped
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    physics = 0
    start = time.perf_counter()
    for _ in range(n_primitives):
        _, _, terminated, truncated, info = env.step(_masked_random(env.action_masks(), rng))
        physics += info["physics_steps"]
        if terminated or truncated:
            env.reset()
    return physics / (time.perf_counter() - start)


def vector_physics_rate(env_id: str, n_primitives: int, n_envs: int = 2) -> float:
    """Physics steps per second of an ``AsyncVectorEnv`` of ``n_envs`` workers (same policy)."""
    vec = gym.vector.AsyncVectorEnv([lambda: gym.make(env_id)] * n_envs)
    try:
        rng = np.random.default_rng(0)
        _, info = vec.reset(seed=0)
        masks = info["action_mask"]
        physics = 0
        start = time.perf_counter()
        for _ in range(n_primitives // n_envs):
            actions = np.array([_masked_random(mask, rng) for mask in masks])
            _, _, _, _, info = vec.step(actions)
            masks = info["action_mask"]
            physics += int(np.sum(info.get("physics_steps", 0)))
        return physics / (time.perf_counter() - start)
    finally:
        vec.close()


def _episodes(env_id: str, n_primitives: int) -> list[tuple[int, list[int]]]:
    """The demonstrated sequences as ``(seed, actions)`` episodes, about ``n_primitives`` long."""
    episodes: list[tuple[int, list[int]]] = []
    for seed, action in _demonstrated_actions(env_id, n_primitives):
        if seed is not None:
            episodes.append((seed, []))
        episodes[-1][1].append(action)
    return episodes


def single_demonstrated_rate(env_id: str, n_primitives: int) -> float:
    """Physics steps per second of one env executing the demonstrated sequences."""
    env = gym.make(env_id).unwrapped
    physics = 0
    start = time.perf_counter()
    for seed, actions in _episodes(env_id, n_primitives):
        env.reset(seed=seed)
        for action in actions:
            _, _, terminated, truncated, info = env.step(action)
            physics += info["physics_steps"]
            if terminated or truncated:
                break
    return physics / (time.perf_counter() - start)


def vector_demonstrated_rate(env_id: str, n_primitives: int, n_envs: int = 2) -> float:
    """Physics steps per second of an ``AsyncVectorEnv`` whose workers execute the same
    demonstrated sequences in lock step (seeds differ), so neither waits for the other."""
    vec = gym.vector.AsyncVectorEnv([lambda: gym.make(env_id)] * n_envs)
    try:
        physics = 0
        start = time.perf_counter()
        for seed, actions in _episodes(env_id, n_primitives):
            vec.reset(seed=[seed * n_envs + i for i in range(n_envs)])
            for action in actions:
                _, _, terminated, truncated, info = vec.step(np.full(n_envs, action))
                physics += int(np.sum(info.get("physics_steps", 0)))
                if np.any(terminated | truncated):
                    break
        return physics / (time.perf_counter() - start)
    finally:
        vec.close()


def run(n_primitives: int = 200, repeats: int = 3) -> list[Row]:
    """One row per task; the speed-up is the best vector rate over the best single rate of
    ``repeats`` alternating runs, which is the most stable figure on a shared machine."""
    rows = []
    for env_id in DEMOS:
        steps_per_s, per_primitive, ratio = step_over_raw(env_id, n_primitives)
        singles = [single_physics_rate(env_id, n_primitives) for _ in range(repeats)]
        vectors = [vector_physics_rate(env_id, 2 * n_primitives) for _ in range(repeats)]
        speedup = max(vectors) / max(singles)
        lock_single = max(single_demonstrated_rate(env_id, n_primitives) for _ in range(repeats))
        lock_vector = max(vector_demonstrated_rate(env_id, n_primitives) for _ in range(repeats))
        rows.append(
            Row(
                env_id,
                n_primitives,
                steps_per_s,
                per_primitive,
                ratio,
                speedup,
                lock_vector / lock_single,
            )
        )
    return rows


def format_table(rows: list[Row]) -> str:
    lines = [
        "| env | primitives | env steps/s | physics steps/primitive | env.step / raw mj_step "
        "| 2-process / 1-process, random policy | 2-process / 1-process, lock-step demos |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row.env_id} | {row.primitives} | {row.steps_per_s:.1f} | "
            f"{row.physics_steps_per_primitive:.0f} | {row.step_over_raw:.3f} | "
            f"{row.vector_speedup:.2f}x | {row.lockstep_speedup:.2f}x |"
        )
    return "\n".join(lines)


def main() -> int:
    rows = run()
    print(format_table(rows))
    load = os.getloadavg()
    print(f"\nload average during the run: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"cores: {os.cpu_count()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
