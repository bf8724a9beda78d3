"""The ``mpgrammar`` command line: parses arguments, calls a library function, prints.

Each subcommand lives in its own module under ``experiments/commands/`` with a
``register(subparsers)`` function that adds its parser and sets ``handler`` to a function
``(args) -> int``.

Exit statuses, decided here in one place:

- 0: done; 1: a result that is not an error but not a success either (``next`` on a prefix no
  sentence starts with, ``compare`` with failed jobs);
- 2: a user's mistake, as one line on stderr and never a traceback: a bad argument (argparse's
  message without its usage block; ``mpgrammar COMMAND --help`` shows the usage), any
  ``mpgrammar.errors.MPGrammarError`` (which every package's own error derives from; limits
  included) and an ``OSError`` of a file;
- 130: interrupted (Ctrl-C);
- 141 (= 128 + SIGPIPE, what ``cat`` or ``seq`` give): the reader of stdout went away
  (``mpgrammar sample G -n 1000000 | head``); nothing is printed.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from mpgrammar.errors import MPGrammarError

# One line per subcommand module; the order is the order of ``mpgrammar --help``.
COMMAND_MODULES = [
    "experiments.commands.demo_commands",
    "experiments.commands.grammar_commands",
    "experiments.commands.induce_commands",
    "experiments.commands.demos_commands",
    "experiments.commands.agent_commands",
    "experiments.commands.generalization_commands",
    "experiments.commands.bench_commands",
]

USAGE_ERROR = 2
INTERRUPTED = 130
BROKEN_PIPE = 141


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser with one-line errors (argparse prints its usage block first)."""

    def error(self, message: str) -> NoReturn:
        self.exit(USAGE_ERROR, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog="mpgrammar",
        description="Induce PCFGs for sequencing movement primitives, and use them.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMAND_MODULES:
        importlib.import_module(module).register(subparsers)
    return parser


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # stdout without a file descriptor (captured in a test)
        pass


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # --help (0) or a bad argument (2, its one line printed)
        return stop.code if isinstance(stop.code, int) else USAGE_ERROR
    try:
        status = int(args.handler(args) or 0)
        sys.stdout.flush()
        return status
    except BrokenPipeError:
        _silence_stdout()
        return BROKEN_PIPE
    except (MPGrammarError, OSError) as error:
        print(f"mpgrammar {args.command}: error: {error}", file=sys.stderr)
        return USAGE_ERROR
    except KeyboardInterrupt:
        print(f"mpgrammar {args.command}: interrupted", file=sys.stderr)
        return INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
