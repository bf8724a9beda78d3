"""The DEMOS text format: one demonstration per line, primitive names separated by whitespace.

``#`` starts a comment; blank lines are ignored.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from grammar.errors import GrammarError
from grammar.files import read_text_file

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
        GrammarError: the text holds no demonstration.
    """
    demos = []
    for number, line in enumerate(text.splitlines(), start=1):
        symbols = tuple(line.split("#", 1)[0].split())
        if symbols:
            demos.append((number, symbols))
    if not demos:
        raise GrammarError(f"{source}: no demonstrations")
    return demos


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
    """Write a DEMOS file (:func:`format_demos`) that :func:`read_demos` reads back."""
    Path(path).write_text(format_demos(demos, comment), encoding="utf-8")
