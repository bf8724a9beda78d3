"""The ``mpgrammar`` command line: parses arguments, calls a library function, prints.

Each subcommand lives in its own module under ``experiments/commands/`` with a
``register(subparsers)`` function that adds its parser and sets ``handler`` to a function
``(args) -> int``. A user's mistake (a project exception or a missing file) becomes one line on
stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from collections.abc import Sequence

# One line per subcommand module; the order is the order of ``mpgrammar --help``.
COMMAND_MODULES = [
    "experiments.commands.demo_commands",
    "experiments.commands.grammar_commands",
    "experiments.commands.induce_commands",
    "experiments.commands.demos_commands",
    "experiments.commands.agent_commands",
    "experiments.commands.bench_commands",
]


def user_errors() -> tuple[type[BaseException], ...]:
    """The exception types that mean "the user's input is at fault"."""
    from grammar.errors import GrammarError

    errors: list[type[BaseException]] = [GrammarError, OSError]
    # Imported lazily so that the grammar commands start without loading MuJoCo.
    for module, name in [("primitives.errors", "PrimitiveError"), ("envs.errors", "EnvError")]:
        if importlib.util.find_spec(module) is not None:
            errors.append(getattr(importlib.import_module(module), name))
    return tuple(errors)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mpgrammar",
        description="Induce PCFGs for sequencing movement primitives, and use them.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMAND_MODULES:
        importlib.import_module(module).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except user_errors() as error:
        print(f"mpgrammar {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mpgrammar {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
