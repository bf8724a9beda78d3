"""Env benchmark: primitive steps per second, env.step over raw mj_step, 2-process vector env.

In one run, for each registered ``MPGrammar/`` task:

* **steps/s**: ``env.step`` calls per second while executing the task's demonstrated sequences
  (cycled, from seeded resets), and physics steps per primitive;
* **step / raw physics**: the total ``env.step`` time over the time of the same physics alone:
  before every step the physics state is copied, and after it the exact control rows the
  executor used are replayed from that copy on a scratch ``MjData``, timing only the
  ``mujoco.mj_step(model, data, nstep=5)`` calls (target <= 1.15);
* **2-process speed-up**: physics steps per second of a 2-process vector env over the same
  envs stepped in this process (``SyncVectorEnv``), both under the same feasible-random policy
  (actions drawn uniformly from ``action_masks()``, seed 0: both do exactly the same physics,
  which the benchmark checks), best of 3 alternating runs each (target >= 1.7 on 2 free
  cores). With 2 envs the 2-process env is Gymnasium's ``AsyncVectorEnv`` (one env per
  worker): primitives last 160-570 physics steps, so the worker with the shorter primitive
  waits for the other at every step. With 4 and 8 envs it is ``envs.vector.GroupedVectorEnv``
  (2 and 4 envs per worker), whose workers' loads even out.

Wall clock with ``time.perf_counter``; the load average is printed beside the table, since other
processes on the machine share the cores. Run: ``python -m experiments.benchmarks.envs`` or
``mpgrammar bench envs``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.vector import GroupedVectorEnv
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
    #: num_envs -> 2-process rate / 1-process rate for that many envs
    speedups: dict[int, float]


#: envs per vector env: 2 (one per worker, AsyncVectorEnv), then groups of 2 and 4 per worker
GROUP_SIZES = (2, 4, 8)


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


def vector_rate(vec: gym.vector.VectorEnv, n_steps: int) -> tuple[float, int]:
    """(physics steps per second, physics steps) of ``n_steps`` vector steps from
    ``reset(seed=0)``, every env choosing uniformly among its feasible primitives (seed 0).

    Every vector env built from the same env functions does exactly the same work here: same
    seeds, same masks, hence the same actions and the same physics."""
    rng = np.random.default_rng(0)
    _, info = vec.reset(seed=0)
    masks = info["action_mask"]
    physics = 0
    start = time.perf_counter()
    for _ in range(n_steps):
        actions = np.array([_masked_random(mask, rng) for mask in masks])
        _, _, _, _, info = vec.step(actions)
        masks = info["action_mask"]
        physics += int(np.sum(info.get("physics_steps", 0)))
    return physics / (time.perf_counter() - start), physics


def _factories(env_id: str, num_envs: int) -> dict[str, Callable[[], gym.vector.VectorEnv]]:
    fns = [lambda: gym.make(env_id)] * num_envs
    parallel: Callable[[], gym.vector.VectorEnv]
    if num_envs == 2:  # one env per worker: Gymnasium's own AsyncVectorEnv
        parallel = lambda: gym.vector.AsyncVectorEnv(fns)  # noqa: E731
    else:
        parallel = lambda: GroupedVectorEnv(fns, num_workers=2)  # noqa: E731
    return {"one": lambda: gym.vector.SyncVectorEnv(fns), "two": parallel}


def speedup(env_id: str, num_envs: int, n_primitives: int, repeats: int) -> float:
    """Best 2-process rate over best 1-process rate of ``repeats`` alternating runs, both
    stepping ``num_envs`` envs for ``n_primitives`` primitives in all."""
    rates: dict[str, list[float]] = {"one": [], "two": []}
    work: set[int] = set()
    for _ in range(repeats):
        for kind, make in _factories(env_id, num_envs).items():
            vec = make()
            try:
                rate, physics = vector_rate(vec, n_primitives // num_envs)
            finally:
                vec.close()
            rates[kind].append(rate)
            work.add(physics)
    if len(work) != 1:  # the comparison is only fair if both did the same physics
        raise RuntimeError(f"{env_id}: runs did different work: {sorted(work)} physics steps")
    return max(rates["two"]) / max(rates["one"])


def run(n_primitives: int = 200, repeats: int = 3) -> list[Row]:
    """One row per task; each speed-up is the best 2-process rate over the best 1-process rate
    of ``repeats`` alternating runs, the most stable figure on a shared machine."""
    rows = []
    for env_id in DEMOS:
        steps_per_s, per_primitive, ratio = step_over_raw(env_id, n_primitives)
        rows.append(
            Row(
                env_id,
                n_primitives,
                steps_per_s,
                per_primitive,
                ratio,
                {n: speedup(env_id, n, 2 * n_primitives, repeats) for n in GROUP_SIZES},
            )
        )
    return rows


def format_table(rows: list[Row]) -> str:
    head = " | ".join(f"2 processes / 1, {n} envs" for n in GROUP_SIZES)
    lines = [
        f"| env | primitives | env steps/s | physics steps/primitive | env.step / raw mj_step "
        f"| {head} |",
        "|---|---|---|---|---|" + "---|" * len(GROUP_SIZES),
    ]
    for row in rows:
        ratios = " | ".join(f"{row.speedups[n]:.2f}x" for n in GROUP_SIZES)
        lines.append(
            f"| {row.env_id} | {row.primitives} | {row.steps_per_s:.1f} | "
            f"{row.physics_steps_per_primitive:.0f} | {row.step_over_raw:.3f} | {ratios} |"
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
