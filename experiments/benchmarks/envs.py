"""Env benchmark: primitive steps per second, env.step over raw mj_step, 2-process vector env.

In one run, for each registered ``MPGrammar/`` task:

* **steps/s**: ``env.step`` calls per second while executing the task's demonstrated sequences
  (cycled, from seeded resets), and physics steps per primitive;
* **step / raw physics**: the total ``env.step`` time over the time of the same physics alone:
  before every step the physics state is copied, and after it the exact control rows the
  executor used are replayed from that copy on a scratch ``MjData``, timing only the
  ``mujoco.mj_step(model, data, nstep=5)`` calls (target <= 1.15);
* **2-process speed-up**: physics steps per second of a 2-process vector env over the same
  envs stepped in this process (``SyncVectorEnv``), best of 3 alternating runs each (target
  >= 1.7 on 2 free cores). Env ``i`` chooses uniformly among its feasible primitives with its
  own generator (seed ``i``), so every run of the same envs does exactly the same physics
  (checked). Three 2-process envs: Gymnasium's ``AsyncVectorEnv`` with 2 envs (one per worker:
  primitives last 160-570 physics steps, so at every step the worker with the shorter one
  waits for the other); ``envs.vector.GroupedVectorEnv`` with 8 envs (4 per worker) stepped
  synchronously, whose workers' loads even out partly; and the same env collected
  asynchronously with ``send``/``recv`` (EnvPool's scheme: the first 4 envs to finish are
  returned, their next actions sent, while the workers go on with the others), where no
  worker waits.

Wall clock with ``time.perf_counter``; the load average is printed beside the table, since other
processes on the machine share the cores. Run: ``python -m experiments.benchmarks.envs`` or
``mpgrammar bench envs``.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import cast

import gymnasium as gym
import mujoco
import numpy as np

from envs.base import PrimitiveEnv
from envs.registry import get_task, load_entry_point, tasks
from envs.vector import GroupedVectorEnv


@dataclass(frozen=True)
class Row:
    env_id: str
    primitives: int
    steps_per_s: float
    physics_steps_per_primitive: float
    step_over_raw: float
    #: column label of :data:`MODES` -> 2-process rate / 1-process rate of the same envs
    speedups: dict[str, float]


def _unwrapped(env_id: str) -> PrimitiveEnv:
    return cast(PrimitiveEnv, gym.make(env_id).unwrapped)


def _demonstrated_actions(env: PrimitiveEnv, n_primitives: int) -> Iterator[int | None]:
    """Actions of demonstrated sequences, ``None`` where a new episode starts (the caller then
    resets with seed = the episode's index): the task's sequences cycled, or for a task with a
    ``demonstration_chooser`` one valid in each episode's situation (the chooser's generator
    seeded with the episode's index)."""
    names = env.primitive_names
    task = get_task(env.task)
    chooser = load_entry_point(task.demonstration_chooser) if task.demonstration_chooser else None
    sequences = sorted(set(task.demonstrations))
    done = episode = 0
    while done < n_primitives:
        yield None
        if chooser is not None:
            sequence = chooser(env.scene, np.random.default_rng(episode))
        else:
            sequence = sequences[episode % len(sequences)]
        for name in sequence[: n_primitives - done]:
            yield names.index(name)
            done += 1
        episode += 1


def step_over_raw(env_id: str, n_primitives: int) -> tuple[float, float, float]:
    """(env steps per s, physics steps per primitive, env.step time / raw mj_step time)."""
    from envs.contexts import primitive_context
    from envs.executor import plan_primitive

    env = _unwrapped(env_id)
    model, data = env.model, env.data
    scratch = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, spec))
    step_time = raw_time = 0.0
    physics_steps = 0
    episode = 0
    for action in _demonstrated_actions(env, n_primitives):
        if action is None:
            env.reset(seed=episode)
            episode += 1
            continue
        mujoco.mj_getState(model, data, state, spec)
        feasible = env.action_masks()[action]
        # Planning reads the state only; the rows are those the step is about to execute.
        # (A contextual primitive is planned in the context the step reads, as the env does.)
        primitive = env._primitives[action]
        context = primitive_context(env.scene, primitive)
        rows = plan_primitive(env.scene, primitive, context) if feasible else None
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
    ``reset(seed=0)``; env ``i`` chooses uniformly among its feasible primitives with its own
    generator (seed ``i``).

    Every vector env of the same env functions does exactly the same work here (same seeds,
    same masks, hence the same actions and the same physics), and so does :func:`async_rate`
    with ``n_steps`` steps per env."""
    rngs = [np.random.default_rng(i) for i in range(vec.num_envs)]
    _, info = vec.reset(seed=0)
    masks = info["action_mask"]
    physics = 0
    start = time.perf_counter()
    for _ in range(n_steps):
        actions = np.array(
            [_masked_random(mask, rng) for mask, rng in zip(masks, rngs, strict=True)]
        )
        _, _, _, _, info = vec.step(actions)
        masks = info["action_mask"]
        physics += int(np.sum(info.get("physics_steps", 0)))
    return physics / (time.perf_counter() - start), physics


def async_rate(vec: GroupedVectorEnv, n_steps: int, batch_size: int) -> tuple[float, int]:
    """As :func:`vector_rate`, collected asynchronously: ``recv`` the first ``batch_size`` envs
    to finish, choose their actions, ``send`` them, until every env took ``n_steps`` steps."""
    rngs = [np.random.default_rng(i) for i in range(vec.num_envs)]
    steps = [0] * vec.num_envs
    physics = 0
    vec.async_reset(seed=0)
    start = time.perf_counter()
    while vec.num_pending:
        _, _, _, _, info = vec.recv(min(batch_size, vec.num_pending))
        physics += int(np.sum(info.get("physics_steps", 0)))
        rows = [r for r, i in enumerate(info["env_id"]) if steps[i] < n_steps]
        if rows:
            ids = [int(info["env_id"][r]) for r in rows]
            actions = [
                _masked_random(info["action_mask"][r], rngs[i])
                for r, i in zip(rows, ids, strict=True)
            ]
            vec.send(actions, ids)
            for i in ids:
                steps[i] += 1
    return physics / (time.perf_counter() - start), physics


#: The 2-process vector envs measured, as ``(column label, envs, how they are stepped)``.
MODES = (
    ("AsyncVectorEnv, 2 envs", 2, "gymnasium-async"),
    ("GroupedVectorEnv step, 8 envs", 8, "grouped-step"),
    ("GroupedVectorEnv send/recv, 8 envs", 8, "grouped-recv"),
)


def _measure(env_id: str, num_envs: int, mode: str, steps_per_env: int) -> tuple[float, int]:
    fns = [lambda: gym.make(env_id)] * num_envs
    vec: gym.vector.VectorEnv
    if mode == "one-process":
        vec = gym.vector.SyncVectorEnv(fns)
    elif mode == "gymnasium-async":
        vec = gym.vector.AsyncVectorEnv(fns)
    else:
        vec = GroupedVectorEnv(fns, num_workers=2)
    try:
        if mode == "grouped-recv":
            return async_rate(vec, steps_per_env, batch_size=num_envs // 2)  # type: ignore[arg-type]
        return vector_rate(vec, steps_per_env)
    finally:
        vec.close()


def speedups(env_id: str, n_primitives: int, repeats: int) -> dict[str, float]:
    """For every mode of :data:`MODES`, its best rate over the best rate of the same envs
    stepped in one process (``SyncVectorEnv``), of ``repeats`` alternating runs, each run
    ``n_primitives`` primitives in all.

    Raises:
        RuntimeError: two runs of the same envs did different physics (an unfair comparison).
    """
    rates: dict[tuple[int, str], list[float]] = {}
    work: dict[int, set[int]] = {}
    runs = sorted({(n, "one-process") for _, n, _ in MODES} | {(n, m) for _, n, m in MODES})
    for _ in range(repeats):
        for num_envs, mode in runs:
            rate, physics = _measure(env_id, num_envs, mode, n_primitives // num_envs)
            rates.setdefault((num_envs, mode), []).append(rate)
            work.setdefault(num_envs, set()).add(physics)
    for num_envs, seen in work.items():
        if len(seen) != 1:
            raise RuntimeError(f"{env_id}, {num_envs} envs: runs did different physics: {seen}")
    return {
        label: max(rates[(n, mode)]) / max(rates[(n, "one-process")]) for label, n, mode in MODES
    }


def run(
    n_primitives: int = 200,
    vector_primitives: int = 960,
    repeats: int = 3,
    env_ids: Sequence[str] | None = None,
) -> list[Row]:
    """One row per task (or per env of ``env_ids``); each speed-up is the best 2-process rate
    over the best 1-process rate of ``repeats`` alternating runs, the most stable figure on a
    shared machine (``vector_primitives=0``: no speed-ups)."""
    rows = []
    if env_ids is None:
        env_ids = [
            spec.env_id
            for spec in tasks().values()
            if spec.demonstrations or spec.demonstration_chooser
        ]
    for env_id in env_ids:
        steps_per_s, per_primitive, ratio = step_over_raw(env_id, n_primitives)
        vector = speedups(env_id, vector_primitives, repeats) if vector_primitives else {}
        rows.append(Row(env_id, n_primitives, steps_per_s, per_primitive, ratio, vector))
    return rows


def format_table(rows: list[Row]) -> str:
    head = " | ".join(f"2 processes / 1: {label}" for label, _, _ in MODES)
    lines = [
        f"| env | primitives | env steps/s | physics steps/primitive | env.step / raw mj_step "
        f"| {head} |",
        "|---|---|---|---|---|" + "---|" * len(MODES),
    ]
    for row in rows:
        ratios = " | ".join(
            f"{row.speedups[label]:.2f}x" if label in row.speedups else "-" for label, _, _ in MODES
        )
        lines.append(
            f"| {row.env_id} | {row.primitives} | {row.steps_per_s:.1f} | "
            f"{row.physics_steps_per_primitive:.0f} | {row.step_over_raw:.3f} | {ratios} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="env.step cost and 2-process vector envs")
    parser.add_argument("--envs", nargs="+", help="env IDs (default: every task's)")
    parser.add_argument("--primitives", type=int, default=200, help="env steps timed per env")
    parser.add_argument("--no-vector", action="store_true", help="skip the 2-process speed-ups")
    args = parser.parse_args(argv)
    rows = run(args.primitives, 0 if args.no_vector else 960, env_ids=args.envs)
    print(format_table(rows))
    load = os.getloadavg()
    print(f"\nload average during the run: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"cores: {os.cpu_count()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
