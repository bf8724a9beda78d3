"""``mpgrammar demos``: record scripted demonstrations in MuJoCo and learn the primitive library."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from experiments.cli_checks import positive_int, seed


def register(subparsers: argparse._SubParsersAction) -> None:
    from envs.registry import tasks

    recordable = {name: spec for name, spec in tasks().items() if spec.recordable}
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
    parser.add_argument("task", choices=list(recordable))
    defaults = ", ".join(f"{spec.n_demos} for {name}" for name, spec in recordable.items())
    parser.add_argument(
        "--n",
        type=positive_int,
        default=None,
        help=f"demonstrations (default: the task's: {defaults})",
    )
    parser.add_argument("--seed", type=seed, default=0)
    parser.add_argument("--out", default="results/demos", help="output directory")
    parser.add_argument(
        "--minari",
        metavar="NAME",
        help="also write the demonstrations as the Minari dataset NAME "
        "('namespace/task/name-v0'): the primitive sequences executed in the task's env",
    )
    parser.add_argument(
        "--minari-path",
        metavar="DIR",
        help="the folder of Minari datasets (default: $MINARI_DATASETS_PATH if set, else "
        "OUT/minari); load it back with MINARI_DATASETS_PATH=DIR",
    )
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
    from envs.registry import get_task

    n_demos = get_task(args.task).n_demos if args.n is None else args.n
    if args.minari:  # a bad or taken dataset ID fails before the recording, not after
        from envs.datasets import check_new_dataset, default_datasets_path

        check_new_dataset(args.minari, args.minari_path or default_datasets_path(args.out))
    start = time.perf_counter()

    def progress(done: int, total: int, sequence: tuple[str, ...]) -> None:
        elapsed = time.perf_counter() - start
        print(f"[{done}/{total}] {elapsed:6.1f} s  {' '.join(sequence)[:70]}", file=sys.stderr)

    output = get_task(args.task).record_and_learn(n_demos, args.seed, args.out, progress)
    print(f"demonstrations: {output.demos_path}")
    print(f"trajectories:   {output.trajectories_path}")
    print(f"library:        {output.library_path} ({', '.join(output.library.names)})")
    print(f"follow:         {output.follow_path}")
    if args.minari:
        from envs.datasets import default_datasets_path, write_minari_dataset
        from grammar.demos import read_demos

        folder = args.minari_path or default_datasets_path(args.out)
        dataset = write_minari_dataset(
            get_task(args.task).env_id,
            read_demos(output.demos_path),
            args.minari,
            folder,
            seed=args.seed,
        )
        print(
            f"minari:         {dataset.path} ({dataset.episodes} episodes, {dataset.steps} "
            f"steps; MINARI_DATASETS_PATH={Path(folder).absolute()})"
        )
    return 0


def show_library(args: argparse.Namespace) -> int:
    from primitives.library import PrimitiveLibrary

    print(PrimitiveLibrary.load(args.path).follow_relation_text(), end="")
    return 0
