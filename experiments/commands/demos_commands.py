"""``mpgrammar demos``: record scripted demonstrations in MuJoCo and learn the primitive library."""

from __future__ import annotations

import argparse
import sys
import time

DEFAULT_DEMOS = {"tictactoe": 16, "toolbox": 3, "kitchen": 40}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demos",
        help="record task demonstrations in physics and learn the primitive library",
        description=(
            "Run the scripted IK demonstrator of a task in MuJoCo, segment and label the "
            "recordings, and learn a ProMP library. Writes TASK.demos, TASK.follow (the "
            "library's follow relation, for 'mpgrammar induce --follow'), "
            "TASK_trajectories.npz and TASK_library.npz into --out."
        ),
    )
    parser.add_argument("task", choices=sorted(DEFAULT_DEMOS))
    parser.add_argument(
        "--n",
        type=int,
        default=None,
        help="demonstrations (default: the paper's 16 for tictactoe, 3 for toolbox; 40 for "
        "kitchen, each 4 random subtasks in a random valid order)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="results/demos", help="output directory")
    parser.set_defaults(handler=run)
    library = subparsers.add_parser(
        "library",
        help="show a primitive library file and its follow relation",
        description=(
            "Load a primitive library (TASK_library.npz of 'mpgrammar demos') and print its "
            "primitives and follow relation; the output is a valid 'mpgrammar induce --follow' "
            "file ('a b' lines: b may follow a)."
        ),
    )
    library.add_argument("path", help="library file (.npz)")
    library.set_defaults(handler=show_library)


def run(args: argparse.Namespace) -> int:
    from envs.recording import record_and_learn

    n_demos = DEFAULT_DEMOS[args.task] if args.n is None else args.n
    start = time.perf_counter()

    def progress(done: int, total: int, sequence: tuple[str, ...]) -> None:
        elapsed = time.perf_counter() - start
        print(f"[{done}/{total}] {elapsed:6.1f} s  {' '.join(sequence)[:70]}", file=sys.stderr)

    if args.task == "kitchen":
        from envs.kitchen.recording import record_and_learn as record_kitchen

        output = record_kitchen(
            n_demos, args.seed, args.out, progress=lambda i, n, run: progress(i, n, run.order)
        )
    else:
        output = record_and_learn(args.task, n_demos, args.seed, args.out, progress)
    print(f"demonstrations: {output.demos_path}")
    print(f"trajectories:   {output.trajectories_path}")
    print(f"library:        {output.library_path} ({', '.join(output.library.names)})")
    print(f"follow:         {output.follow_path}")
    return 0


def show_library(args: argparse.Namespace) -> int:
    from primitives.library import PrimitiveLibrary

    print(PrimitiveLibrary.load(args.path).follow_relation_text(), end="")
    return 0
