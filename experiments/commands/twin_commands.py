"""``mpgrammar twin-train | twin-tune``: PPO in a task's physics-free twin (``envs.symbolic``).

``twin-train TASK --agent ppo --steps N --seed S --out DIR`` trains up to N decisions in the
twin (stopping at 90% success unless ``--no-stop``), writes ``DIR/learning_curve.csv``,
``DIR/learning_curve.png``, ``DIR/summary.json`` and ``DIR/agent/``, and with
``--physics-episodes K`` evaluates the policy in physics; the PPO settings are the task's tuned
ones (``experiments.studies.twins.tuning``) under ``--set``. ``twin-tune`` runs the study's grid
(``experiments/studies/twins/settings.toml``) and writes ``DIR/tuning.csv``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from agents.twin_training import TWIN_KINDS
from experiments.cli_checks import add_ppo_settings, int_at_least, positive_int, seed


def _task_names() -> tuple[str, ...]:
    from envs.registry import tasks

    return tuple(name for name, spec in tasks().items() if spec.twin_entry_point)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg,unused-ignore]
    train = subparsers.add_parser(
        "twin-train", help="train PPO in a task's physics-free twin, evaluate it in physics"
    )
    train.add_argument("task", choices=_task_names())
    train.add_argument("--agent", required=True, choices=TWIN_KINDS)
    train.add_argument("--steps", type=positive_int, default=1_000_000, help="decision budget")
    train.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    train.add_argument("--out", required=True, help="output directory")
    train.add_argument(
        "--eval-every", type=positive_int, default=4096, help="decisions between evaluations"
    )
    train.add_argument(
        "--eval-episodes", type=positive_int, default=50, help="episodes per evaluation"
    )
    train.add_argument(
        "--physics-episodes",
        type=int_at_least(0),
        default=0,
        help="episodes of the physics evaluation at the end (default 0: none)",
    )
    train.add_argument(
        "--n-envs", type=positive_int, default=8, help="twin copies per rollout (default 8)"
    )
    train.add_argument("--no-stop", action="store_true", help="train on after reaching 90%%")
    add_ppo_settings(train)
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(handler=twin_train_command)

    tune = subparsers.add_parser("twin-tune", help="PPO's documented grid in a task's twin")
    tune.add_argument("task", choices=_task_names())
    tune.add_argument("--agent", required=True, choices=TWIN_KINDS)
    tune.add_argument("--steps", type=positive_int, default=200_000, help="budget per setting")
    tune.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    tune.add_argument("--out", required=True, help="output directory")
    tune.add_argument("--eval-every", type=positive_int, default=4096)
    tune.add_argument("--eval-episodes", type=positive_int, default=50)
    tune.set_defaults(handler=twin_tune_command)


def _describe(run: Any) -> str:
    reached = "not reached" if run.decisions_to_90 is None else f"{run.decisions_to_90}"
    twin = run.twin
    line = (
        f"{run.kind} in the {run.task} twin: {run.env_steps} decisions of {run.budget}, "
        f"{run.wall_clock_s:.1f} s; decisions to 90%: {reached}; final twin success "
        f"{twin.success_rate:.2f} [{twin.success_low:.2f}, {twin.success_high:.2f}]"
    )
    if run.physics is not None:
        physics = run.physics
        line += (
            f"; in physics {physics.success_rate:.2f} [{physics.success_low:.2f}, "
            f"{physics.success_high:.2f}] over {physics.episodes} episodes"
        )
    return line


def twin_train_command(args: argparse.Namespace) -> int:
    from agents.twin_training import train_in_twin
    from experiments.plots import plot_learning_curve
    from experiments.studies.twins.tuning import tuned_ppo_kwargs

    run = train_in_twin(
        args.task,
        args.agent,
        args.steps,
        args.seed,
        args.out,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        ppo_kwargs=dict(args.set),
        physics_episodes=args.physics_episodes,
        stop_on_success=not args.no_stop,
        progress_bar=not args.no_progress,
        n_envs=args.n_envs,
        ppo_defaults=tuned_ppo_kwargs(args.task),
    )
    out = Path(args.out)
    plot_learning_curve(
        run.training.curve, out / "learning_curve.png", f"{args.agent}, {args.task} twin"
    )
    print(_describe(run))
    print(f"learning curve: {out / 'learning_curve.csv'} and {out / 'learning_curve.png'}")
    print(f"summary: {out / 'summary.json'}")
    return 0


def twin_tune_command(args: argparse.Namespace) -> int:
    from experiments.studies.twins.tuning import (
        TUNING_FILE,
        best_setting,
        tune_in_twin,
        tuning_settings,
    )

    grid = tuning_settings().grid
    runs = tune_in_twin(
        args.task,
        args.agent,
        args.steps,
        args.seed,
        args.out,
        grid,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
    )
    for index, run in enumerate(runs):
        print(f"setting {index} {dict(grid[index])}: {_describe(run)}")
    best = best_setting(runs)
    print(f"best: setting {best} {dict(grid[best])}")
    print(f"table: {Path(args.out) / TUNING_FILE}")
    return 0
