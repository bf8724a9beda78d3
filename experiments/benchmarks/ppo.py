"""PPO training throughput: one env in SB3's ``DummyVecEnv`` against several envs on 2 cores.

For each MuJoCo task, in one run, MaskablePPO (feasibility masks; the gating agent that trains
in physics) learns for the same number of env steps through each training ``VecEnv`` of
:func:`agents.training.training_vec_env`, with the same transitions per update
(``n_steps x n_envs = 128``, :func:`agents.training.per_env_ppo_kwargs`) and PPO's other
settings unchanged:

* ``DummyVecEnv``, 1 env (``n_steps`` 128): what ``train_gating`` does by default;
* SB3's ``SubprocVecEnv`` with 2 envs (one process per core), 8 and 16 (processes that the OS
  schedules on the 2 cores, which balances their loads);
* :class:`agents.vec_env.GroupedVecEnv` with 8 and 16 envs in 2 worker processes.

``--settings tuned`` uses each task's tuned settings instead (``experiments.studies.twins``: 2048
transitions per update in minibatches of 256, what ``train``, ``compare`` and ``twin-train``
use now), so the updates take a smaller share of the wall clock; give ``--steps`` a multiple of
2048 so that every run ends on an update.

Throughput is env steps (primitives) per second of ``model.learn`` wall clock, rollouts and
updates included, env construction excluded. Other processes share the machine's cores, so
each configuration runs once per round, in an order rotated from round to round, and the table
gives the best rate over the rounds (the figure least disturbed by the others, as ``bench
envs`` does) and its ratio to the best 1-env rate, with every round's rate beside. Policies
differ between configurations (different rollouts), and so does the physics per primitive
(160-570 physics steps), so physics steps per second are printed too. The load average is
printed before and after.

Run: ``python -m experiments.benchmarks.ppo [--steps N] [--rounds R] [--settings tuned]`` or
``mpgrammar bench ppo``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass

import envs  # noqa: F401 - registers the MPGrammar IDs
from agents.gating import configure_torch, make_gating_agent
from agents.training import per_env_ppo_kwargs, training_ppo_kwargs, training_vec_env
from experiments.studies.twins.tuning import tuned_ppo_kwargs_for_env

TASKS = ("MPGrammar/TicTacToeTurn-v0", "MPGrammar/ToolboxAssembly-v0")
#: label, backend, envs, worker processes
CONFIGS = (
    ("DummyVecEnv, 1 env", "dummy", 1, 1),
    ("SubprocVecEnv, 2 envs", "subproc", 2, 2),
    ("SubprocVecEnv, 8 envs", "subproc", 8, 8),
    ("SubprocVecEnv, 16 envs", "subproc", 16, 16),
    ("GroupedVecEnv, 8 envs / 2 workers", "grouped", 8, 2),
    ("GroupedVecEnv, 16 envs / 2 workers", "grouped", 16, 2),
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


SETTINGS = ("default", "tuned")


def settings_for(env_id: str, n_envs: int, settings: str) -> dict[str, object]:
    """PPO's settings for ``n_envs`` envs: the defaults (128 transitions per update) or the
    task's tuned ones, the rollout shared among the envs either way."""
    if settings == "default":
        return per_env_ppo_kwargs(n_envs)
    return training_ppo_kwargs(n_envs, ppo_defaults=tuned_ppo_kwargs_for_env(env_id))


def measure(
    env_id: str,
    backend: str,
    n_envs: int,
    workers: int,
    steps: int,
    seed: int,
    settings: str = "default",
) -> tuple[int, int, float]:
    """``(env_steps, physics_steps, seconds)`` of MaskablePPO learning ``steps`` env steps."""
    counter = training_vec_env(
        "maskable-ppo", env_id, n_envs=n_envs, vec_env=backend, num_workers=workers
    )
    try:
        agent = make_gating_agent(
            "maskable-ppo", counter, seed, ppo_kwargs=settings_for(env_id, n_envs, settings)
        )
        started = time.perf_counter()
        agent.model.learn(steps)
        seconds = time.perf_counter() - started
    finally:
        counter.close()
    return counter.env_steps, counter.physics_steps, seconds


def run(
    steps: int = 512,
    rounds: int = 3,
    tasks: tuple[str, ...] = TASKS,
    configs: tuple[tuple[str, str, int, int], ...] = CONFIGS,
    settings: str = "default",
) -> list[Measurement]:
    configure_torch()
    rows = []
    for env_id in tasks:
        for index in range(rounds):
            shift = index % len(configs)
            for label, backend, n_envs, workers in configs[shift:] + configs[:shift]:
                env_steps, physics_steps, seconds = measure(
                    env_id, backend, n_envs, workers, steps, index, settings
                )
                rows.append(Measurement(env_id, label, index, env_steps, physics_steps, seconds))
    return rows


def format_table(
    rows: list[Measurement], configs: tuple[tuple[str, str, int, int], ...] = CONFIGS
) -> str:
    """One line per task and configuration: best rates over the rounds, their ratio to the best
    1-env rates, and every round's env steps per second (in round order)."""
    lines = [
        "| task | training VecEnv | env steps/s (best) | x 1 env | physics steps/s (best) "
        "| x 1 env | env steps/s, every round |",
        "|---|---|---:|---:|---:|---:|---|",
    ]
    for env_id in dict.fromkeys(r.env_id for r in rows):
        best: dict[str, tuple[float, float]] = {}
        for label, *_ in configs:
            runs = sorted(
                (r for r in rows if r.env_id == env_id and r.label == label),
                key=lambda r: r.round,
            )
            best[label] = (max(r.env_rate for r in runs), max(r.physics_rate for r in runs))
            base_env, base_physics = best[configs[0][0]]
            every = " / ".join(f"{r.env_rate:.1f}" for r in runs)
            lines.append(
                f"| {env_id.split('/')[-1]} | {label} | {best[label][0]:.1f} "
                f"| {best[label][0] / base_env:.2f} | {best[label][1]:.0f} "
                f"| {best[label][1] / base_physics:.2f} | {every} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=512, help="env steps per training run")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of all configurations")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), help="env IDs")
    parser.add_argument(
        "--configs",
        type=lambda text: [int(i) for i in text.split(",")],
        default=list(range(len(CONFIGS))),
        help="indices into CONFIGS, comma-separated (the first is the baseline; default all)",
    )
    parser.add_argument(
        "--settings",
        choices=SETTINGS,
        default="default",
        help="PPO's defaults (128 transitions per update) or each task's tuned settings",
    )
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    configs = tuple(CONFIGS[i] for i in args.configs)
    before = os.getloadavg()
    rows = run(args.steps, args.rounds, tuple(args.tasks), configs, args.settings)
    after = os.getloadavg()
    print(format_table(rows, configs))
    print(f"\nload average before: {before[0]:.2f} {before[1]:.2f} {before[2]:.2f}")
    print(f"load average after:  {after[0]:.2f} {after[1]:.2f} {after[2]:.2f}")
    print(
        f"cores: {os.cpu_count()}; {args.steps} env steps per run, PPO settings "
        f"{args.settings}, best of {args.rounds} rounds"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
