"""``mpgrammar generalization``: each demonstration-based agent's language and success against the
number of demonstrations (the study ``experiments.studies.generalization``)."""

from __future__ import annotations

import argparse
import sys


def _counts(text: str) -> tuple[int, ...]:
    try:
        counts = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected counts like 1,2,4, got {text!r}") from None
    if not counts or min(counts) < 1:
        raise argparse.ArgumentTypeError(f"counts must be positive integers, got {text!r}")
    return counts


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg,unused-ignore]
    from envs.registry import task_names
    from experiments.cli_checks import non_negative_int, positive_int
    from experiments.studies.generalization.grid import PAPER_PRIOR, demonstration_agents
    from experiments.studies.generalization.settings import generalization_settings
    from grammar.priors import PRIORS

    defaults = generalization_settings()
    counts = ",".join(str(k) for k in defaults.counts)

    parser = subparsers.add_parser(
        "generalization",
        help="precision/recall of each agent's language and its success vs demonstrations",
        description=(
            "For each number of demonstrations and seed, draw that many demonstrations (the "
            "seed's permutation of the pool, nested across counts), build every "
            "demonstration-based agent from them, and measure the precision and recall of its "
            "language against the task's valid sentences (exact for pcfg, beam, replay and "
            "ngram; from the physics rollouts for bc) and its success in physics with a 95%% "
            "Wilson CI. Writes OUT/generalization.csv, generalization.md, generalization.png."
        ),
    )
    parser.add_argument("task", choices=task_names())
    parser.add_argument(
        "--demos",
        type=_counts,
        default=defaults.counts,
        help=f"comma-separated demonstration counts (default {counts})",
    )
    parser.add_argument(
        "--seeds",
        type=positive_int,
        default=defaults.seeds,
        help=f"seeds (default {defaults.seeds})",
    )
    parser.add_argument("--out", default="results/generalization", help="output directory")
    parser.add_argument(
        "--agents",
        nargs="+",
        default=list(demonstration_agents()),
        help=f"of {', '.join(demonstration_agents())} (default: all)",
    )
    parser.add_argument(
        "--episodes",
        type=non_negative_int,
        default=defaults.episodes,
        help="physics episodes per agent, count and seed (0: languages only; default "
        f"{defaults.episodes})",
    )
    parser.add_argument(
        "--demos-file",
        metavar="DEMOS",
        help="draw from this DEMOS file (e.g. 'mpgrammar demos' output) instead of the task's "
        "scripted demonstrations (the v1 tasks: instead of their 16 shipped recordings, "
        "compare's pool)",
    )
    parser.add_argument("--workers", type=positive_int, help="local processes (default: CPUs)")
    parser.add_argument("--ray", metavar="ADDRESS", help="run the jobs on Ray ('auto' or address)")
    parser.add_argument(
        "--iterations",
        type=positive_int,
        default=defaults.induction_iterations,
        help="pcfg induction MCMC iterations",
    )
    parser.add_argument(
        "--prior",
        choices=list(PRIORS),
        default=PAPER_PRIOR,
        help=f"the pcfg induction's prior (default {PAPER_PRIOR}, the paper's)",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from experiments.studies.generalization.grid import generalization
    from grammar.demos import read_demos

    def progress(message: str) -> None:
        print(f"generalization: {message}", file=sys.stderr, flush=True)

    demonstrations = read_demos(args.demos_file) if args.demos_file else None
    result = generalization(
        args.task,
        counts=args.demos,
        seeds=args.seeds,
        out_dir=args.out,
        agents=args.agents,
        episodes=args.episodes,
        demonstrations=demonstrations,
        workers=args.workers,
        ray_address=args.ray,
        induction_iterations=args.iterations,
        progress=progress,
        prior=args.prior,
    )
    print((result.out_dir / "generalization.md").read_text(), end="")
    print(f"written: {result.out_dir}/generalization.csv, generalization.md, generalization.png")
    print(f"{len(result.rows)} jobs in {result.wall_clock_s:.0f} s")
    if result.failures:
        print(f"mpgrammar generalization: {len(result.failures)} job(s) failed", file=sys.stderr)
        return 1
    return 0
