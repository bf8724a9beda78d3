"""``mpgrammar demos``: record scripted demonstrations in MuJoCo and learn the primitive library."""

from __future__ import annotations

import argparse
import sys
import time

DEFAULT_DEMOS = {"tictactoe": 16, "toolbox": 3}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demos",
        help="record task demonstrations in physics and learn the primitive library",
        description=(
            "Run the scripted IK demonstrator of a task in MuJoCo, segment and label the "
            "recordings, and learn a ProMP library. Writes TASK.demos, "
            "TASK_trajectories.npz and TASK_library.npz into --out."
        ),
    )
    parser.add_argument("task", choices=sorted(DEFAULT_DEMOS))
    parser.add_argument(
        "--n",
        type=int,
        default=None,
        help="demonstrations (default: the paper's 16 for tictactoe, 3 for toolbox)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="results/demos", help="output directory")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from envs.recording import record_and_learn

    n_demos = DEFAULT_DEMOS[args.task] if args.n is None else args.n
    start = time.perf_counter()

    def progress(done: int, total: int, sequence: tuple[str, ...]) -> None:
        elapsed = time.perf_counter() - start
        print(f"[{done}/{total}] {elapsed:6.1f} s  {' '.join(sequence)[:70]}", file=sys.stderr)

    output = record_and_learn(args.task, n_demos, args.seed, args.out, progress)
    print(f"demonstrations: {output.demos_path}")
    print(f"trajectories:   {output.trajectories_path}")
    print(f"library:        {output.library_path} ({', '.join(output.library.names)})")
    return 0
