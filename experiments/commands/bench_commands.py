"""``mpgrammar bench NAME``: run a benchmark under ``experiments/benchmarks/`` and print it.

Add a benchmark by adding one entry to ``BENCHMARKS``: a name and a function returning the exit
status (import inside the function so that ``mpgrammar --help`` stays fast).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable


def _parser() -> int:
    from experiments.benchmarks.parser import main

    return main()


def _envs() -> int:
    from experiments.benchmarks.envs import main

    return main([])


def _induction() -> int:
    from experiments.benchmarks import induction, induction_memory

    return max(induction.main(), induction_memory.main())


def _kitchen() -> int:
    from experiments.benchmarks.kitchen import main

    return main([])


def _toolbox_v1() -> int:
    from experiments.benchmarks.toolbox_v1 import main

    return main([])


def _primitives() -> int:
    from experiments.benchmarks import object_offset, primitives

    status = primitives.main()
    print()
    return max(status, object_offset.main())


def _ppo() -> int:
    from experiments.benchmarks.ppo import main

    return main([])


def _situations() -> int:
    from experiments.benchmarks.situations import main

    return main([])


BENCHMARKS: dict[str, Callable[[], int]] = {
    "parser": _parser,
    "envs": _envs,
    "primitives": _primitives,
    "toolbox-v1": _toolbox_v1,
    "induction": _induction,
    "ppo": _ppo,
    "kitchen": _kitchen,
    "situations": _situations,
}


def register(subparsers: argparse._SubParsersAction) -> None:
    bench = subparsers.add_parser("bench", help="run a benchmark and print its table")
    bench.add_argument("name", choices=[*BENCHMARKS, "all"], help="which benchmark ('all': each)")
    bench.set_defaults(handler=bench_command)


def bench_command(args: argparse.Namespace) -> int:
    names = list(BENCHMARKS) if args.name == "all" else [args.name]
    status = 0
    for name in names:
        if len(names) > 1:
            print(f"## {name}\n")
        status = max(status, BENCHMARKS[name]())
    return status
