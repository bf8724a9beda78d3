"""``mpgrammar demo``: the main job (``make demo``), end to end on one task
(:mod:`experiments.pipeline`)."""

from __future__ import annotations

import argparse
import time

from experiments.cli_checks import non_negative_int, positive_int, seed


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="the main job: MuJoCo demonstrations -> ProMPs -> induced grammar -> PCFG policy",
        description=(
            "Record scripted demonstrations in MuJoCo, learn the ProMP library, induce a grammar "
            "by MCMC, run the PCFG policy in the task's env and render one episode."
        ),
    )
    from envs.registry import task_names

    parser.add_argument("task", nargs="?", default="tictactoe", choices=task_names())
    parser.add_argument("--out", default="results/demo", help="output directory")
    parser.add_argument("--seed", type=seed, default=0)
    parser.add_argument("--episodes", type=positive_int, default=20, help="evaluation episodes")
    parser.add_argument("--iterations", type=non_negative_int, default=400, help="MCMC iterations")
    parser.add_argument("--no-gif", action="store_true", help="skip rendering")
    parser.set_defaults(handler=demo_command)


def demo_command(args: argparse.Namespace) -> int:
    from experiments.pipeline import run_main_job
    from experiments.plots import plot_posteriors
    from grammar.reproduce import accepted_series
    from grammar.text import pretty

    started = time.perf_counter()
    result = run_main_job(
        args.task,
        args.out,
        seed=args.seed,
        episodes=args.episodes,
        iterations=args.iterations,
        gif=not args.no_gif,
        log=lambda line: print(line, flush=True),
    )
    figure = plot_posteriors(
        accepted_series(result.trace_path),
        f"{args.out}/{args.task}_posteriors.png",
        title=f"{args.task}: normalised posteriors over the accepted grammars",
    )
    print(f"\nInduced grammar ({result.grammar_path}; posterior plot {figure}):\n")
    print(pretty(result.grammar))
    evaluation = result.evaluation
    print(
        f"PCFG policy success rate: {evaluation.success_rate:.0%} "
        f"({evaluation.successes}/{evaluation.episodes}); "
        f"done in {time.perf_counter() - started:.0f} s; files in {args.out}/"
    )
    return 0
