"""The ``mpgrammar`` command line: parses arguments, calls a library function, prints.

Each subcommand lives in its own module under ``experiments/commands/`` with a
``register(subparsers)`` function that adds its parser and sets ``handler`` to a function
``(args) -> int``. A user's mistake (any ``mpgrammar.errors.MPGrammarError``, which every
package's own error derives from, or an ``OSError`` of a file) becomes one line on stderr and
exit status 2, never a traceback: caught here, in one place.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from mpgrammar.errors import MPGrammarError

# One line per subcommand module; the order is the order of ``mpgrammar --help``.
COMMAND_MODULES = [
    "experiments.commands.demo_commands",
    "experiments.commands.grammar_commands",
    "experiments.commands.induce_commands",
    "experiments.commands.demos_commands",
    "experiments.commands.agent_commands",
    "experiments.commands.bench_commands",
]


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
    except (MPGrammarError, OSError) as error:
        print(f"mpgrammar {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mpgrammar {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
