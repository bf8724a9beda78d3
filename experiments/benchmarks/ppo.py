"""PPO training throughput: one env in SB3's ``DummyVecEnv`` against several envs on 2 cores.

For each MuJoCo task, in one run, MaskablePPO (feasibility masks; the gating agent that trains
in physics) learns for the same number of env steps through each training ``VecEnv`` of
:func:`agents.training.training_vec_env`, with the same transitions per update
(``n_steps x n_envs = 128``, :func:`agents.training.per_env_ppo_kwargs`) and PPO's other
settings unchanged:

* ``DummyVecEnv``, 1 env (``n_steps`` 128): what ``train_gating`` does by default;
* SB3's ``SubprocVecEnv`` with 2 envs (one process per core), 8 and 16 (processes that the OS
  schedules on the 2 cores, which balances their loads);
* :class:`agents.vec_env.GroupedVecEnv` with 8 and 16 envs in 2 worker processes, and 16 in 4.

Throughput is env steps (primitives) per second of ``model.learn`` wall clock, rollouts and
updates included, env construction excluded; the ratio is each run's rate over the 1-env rate
of the same round. Policies differ between configurations (different rollouts), and so does
the physics per primitive (160-570 physics steps), so physics steps per second and their ratio
are printed beside. The configurations of a round run one after the other, the 1-env first;
the load average is printed before and after, since other processes share the cores.

Run: ``python -m experiments.benchmarks.ppo [--steps N] [--rounds R]`` or ``mpgrammar bench ppo``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass

import envs  # noqa: F401 - registers the MPGrammar IDs
from agents.gating import configure_torch, make_gating_agent
from agents.training import per_env_ppo_kwargs, training_vec_env

TASKS = ("MPGrammar/TicTacToeTurn-v0", "MPGrammar/ToolboxAssembly-v0")
#: label, backend, envs, worker processes
CONFIGS = (
    ("DummyVecEnv, 1 env", "dummy", 1, 1),
    ("SubprocVecEnv, 2 envs", "subproc", 2, 2),
    ("SubprocVecEnv, 8 envs", "subproc", 8, 8),
    ("SubprocVecEnv, 16 envs", "subproc", 16, 16),
    ("GroupedVecEnv, 8 envs / 2 workers", "grouped", 8, 2),
    ("GroupedVecEnv, 16 envs / 2 workers", "grouped", 16, 2),
    ("GroupedVecEnv, 16 envs / 4 workers", "grouped", 16, 4),
)


@dataclass(frozen=True)
class Measurement:
    env_id: str
    label: str
    round: int
    env_steps: int
    physics_steps: int
    seconds: float

    @property
    def env_rate(self) -> float:
        return self.env_steps / self.seconds

    @property
    def physics_rate(self) -> float:
        return self.physics_steps / self.seconds


def measure(
    env_id: str, backend: str, n_envs: int, workers: int, steps: int, seed: int
) -> tuple[int, int, float]:
    """``(env_steps, physics_steps, seconds)`` of MaskablePPO learning ``steps`` env steps."""
    counter = training_vec_env(
        "maskable-ppo", env_id, n_envs=n_envs, vec_env=backend, num_workers=workers
    )
    try:
        agent = make_gating_agent(
            "maskable-ppo", counter, seed, ppo_kwargs=per_env_ppo_kwargs(n_envs)
        )
        started = time.perf_counter()
        agent.model.learn(steps)
        seconds = time.perf_counter() - started
    finally:
        counter.close()
    return counter.env_steps, counter.physics_steps, seconds


def run(steps: int = 768, rounds: int = 1, tasks: tuple[str, ...] = TASKS) -> list[Measurement]:
    configure_torch()
    rows = []
    for env_id in tasks:
        for index in range(rounds):
            for label, backend, n_envs, workers in CONFIGS:
                env_steps, physics_steps, seconds = measure(
                    env_id, backend, n_envs, workers, steps, index
                )
                rows.append(Measurement(env_id, label, index, env_steps, physics_steps, seconds))
    return rows


def format_table(rows: list[Measurement]) -> str:
    baseline = {(r.env_id, r.round): r for r in rows if r.label == CONFIGS[0][0]}
    lines = [
        "| task | training VecEnv | env steps/s | physics steps/s | x env steps/s | x physics/s |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for env_id in dict.fromkeys(r.env_id for r in rows):
        for label, *_ in CONFIGS:
            runs = [r for r in rows if r.env_id == env_id and r.label == label]
            base = [baseline[(r.env_id, r.round)] for r in runs]
            env_ratios = [r.env_rate / b.env_rate for r, b in zip(runs, base, strict=True)]
            physics_ratios = [
                r.physics_rate / b.physics_rate for r, b in zip(runs, base, strict=True)
            ]

            def joined(values: list[float], digits: int) -> str:
                return " / ".join(f"{v:.{digits}f}" for v in values)

            lines.append(
                f"| {env_id.split('/')[-1]} | {label} "
                f"| {joined([r.env_rate for r in runs], 1)} "
                f"| {joined([r.physics_rate for r in runs], 0)} "
                f"| {joined(env_ratios, 2)} | {joined(physics_ratios, 2)} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=768, help="env steps per training run")
    parser.add_argument("--rounds", type=int, default=1, help="rounds of all configurations")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    before = os.getloadavg()
    rows = run(args.steps, args.rounds)
    after = os.getloadavg()
    print(format_table(rows))
    print(f"\nload average before: {before[0]:.2f} {before[1]:.2f} {before[2]:.2f}")
    print(f"load average after:  {after[0]:.2f} {after[1]:.2f} {after[2]:.2f}")
    print(f"cores: {os.cpu_count()}; {args.steps} env steps per run, 128 transitions per update")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
