"""The DEMOS text format: one demonstration per line, primitive names separated by whitespace.

``#`` starts a comment; blank lines are ignored; a UTF-8 byte-order mark at the start is dropped.
A primitive name follows the grammar text format's rule for symbols
(:func:`grammar.text.symbol_problem`), so that an induced grammar can always be written.

Limits (:mod:`mpgrammar.limits`), checked while reading: ``MPGRAMMAR_MAX_DEMO_LENGTH``
primitives per demonstration and ``MPGRAMMAR_MAX_DEMOS_PRIMITIVES`` in all; the induction adds
``MPGRAMMAR_MAX_INDUCTION_DEMOS`` and ``MPGRAMMAR_MAX_INDUCTION_SYMBOLS``
(:func:`check_induction_size`).
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

from grammar.errors import GrammarError
from grammar.files import BYTE_ORDER_MARK, read_text_file, write_text_file
from grammar.text import symbol_problem
from mpgrammar.limits import (
    MAX_DEMO_LENGTH,
    MAX_DEMOS_PRIMITIVES,
    MAX_INDUCTION_DEMOS,
    MAX_INDUCTION_SYMBOLS,
    induction_symbols,
)

Demonstration = tuple[str, ...]


def parse_demos(text: str, source: str = "<demos>") -> list[Demonstration]:
    """The demonstrations of a DEMOS text, in file order (duplicates kept).

    Raises:
        GrammarError: the text holds no demonstration.
    """
    return [demo for _, demo in parse_numbered_demos(text, source)]


def parse_numbered_demos(text: str, source: str = "<demos>") -> list[tuple[int, Demonstration]]:
    """As :func:`parse_demos`, each demonstration with its 1-based line number.

    Raises:
        GrammarError: the text holds no demonstration, or a primitive name the grammar text
            format cannot write.
        LimitError: a demonstration longer than ``MPGRAMMAR_MAX_DEMO_LENGTH``, or more than
            ``MPGRAMMAR_MAX_DEMOS_PRIMITIVES`` primitives in all.
    """
    demos = []
    total = 0
    known: set[str] = set()
    for number, line in enumerate(text.removeprefix(BYTE_ORDER_MARK).splitlines(), start=1):
        names = line.split("#", 1)[0].split()
        if not names:
            continue
        MAX_DEMO_LENGTH.check(len(names), f"{source}:{number}", "demonstration")
        symbols = tuple(sys.intern(name) for name in names)
        total += len(symbols)
        MAX_DEMOS_PRIMITIVES.check(total, f"{source}:{number}", "demonstrations", at_least=True)
        for symbol in set(symbols) - known:
            problem = symbol_problem(symbol)
            if problem is not None:
                raise GrammarError(f"{source}:{number}: {problem}")
            known.add(symbol)
        demos.append((number, symbols))
    if not demos:
        raise GrammarError(f"{source}: no demonstrations")
    return demos


def check_induction_size(
    numbered: Sequence[tuple[int, Sequence[str]]], source: str = "<demonstrations>"
) -> None:
    """Check that inducing a grammar from these demonstrations stays within its memory bound.

    The induction's memory grows with the cube of the distinct demonstrations' lengths and with
    the square of their number (see :mod:`mpgrammar.limits`): at most
    ``MPGRAMMAR_MAX_INDUCTION_DEMOS`` distinct demonstrations, and ``sum L (L - 1) (L + 4) / 6``
    over them within ``MPGRAMMAR_MAX_INDUCTION_SYMBOLS``.

    Raises:
        LimitError: naming the limit (and the longest demonstration's line).
    """
    first: dict[tuple[str, ...], int] = {}
    for line, demo in numbered:
        first.setdefault(tuple(demo), line)
    MAX_INDUCTION_DEMOS.check(
        len(first), source, "induction", "the merge domain grows with their square"
    )
    needed = induction_symbols([len(demo) for demo in first])
    if needed > MAX_INDUCTION_SYMBOLS.value:
        longest = max(first, key=len)
        MAX_INDUCTION_SYMBOLS.check(
            needed,
            source,
            "the induction's chunk domain",
            f"it grows with the cube of a demonstration's length, and the longest of the "
            f"{len(first)} distinct demonstration(s), line {first[longest]}, has "
            f"{len(longest)} primitives",
        )


def check_terminals(
    numbered: Iterable[tuple[int, Demonstration]], terminals: Iterable[str], source: str
) -> None:
    """Check that every symbol of every demonstration is one of ``terminals``.

    Raises:
        GrammarError: ``source:line: unknown primitive 'name'`` for the first offender.
    """
    known = set(terminals)
    for number, demo in numbered:
        for symbol in demo:
            if symbol not in known:
                raise GrammarError(
                    f"{source}:{number}: unknown primitive {symbol!r} (not a terminal of the "
                    "grammar)"
                )


def read_demos(path: str | Path) -> list[Demonstration]:
    """Read a DEMOS file.

    Raises:
        GrammarError: the file is missing, unreadable or empty.
    """
    return [demo for _, demo in read_numbered_demos(path)]


def read_numbered_demos(path: str | Path) -> list[tuple[int, Demonstration]]:
    """Read a DEMOS file, each demonstration with its 1-based line number.

    Raises:
        GrammarError: the file is missing, unreadable or empty.
    """
    text = read_text_file(path, "demonstrations")
    return parse_numbered_demos(text, str(path))


def format_demos(demos: Iterable[Iterable[str]], comment: str = "") -> str:
    """Demonstrations in the DEMOS format, after an optional ``# comment`` line."""
    header = f"# {comment}\n" if comment else ""
    return header + "".join(" ".join(demo) + "\n" for demo in demos)


def write_demos(path: str | Path, demos: Iterable[Iterable[str]], comment: str = "") -> None:
    """Write a DEMOS file (:func:`format_demos`) that :func:`read_demos` reads back, atomically.

    Raises:
        GrammarError: the file cannot be written (the message names it).
    """
    write_text_file(path, format_demos(demos, comment), "demonstrations")
