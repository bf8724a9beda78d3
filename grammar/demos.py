"""The DEMOS text format: one demonstration per line, primitive names separated by whitespace.

``#`` starts a comment; blank lines are ignored.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from grammar.errors import GrammarError

Demonstration = tuple[str, ...]


def parse_demos(text: str, source: str = "<demos>") -> list[Demonstration]:
    """The demonstrations of a DEMOS text, in file order (duplicates kept).

    Raises:
        GrammarError: the text holds no demonstration.
    """
    demos = []
    for line in text.splitlines():
        symbols = tuple(line.split("#", 1)[0].split())
        if symbols:
            demos.append(symbols)
    if not demos:
        raise GrammarError(f"{source}: no demonstrations")
    return demos


def read_demos(path: str | Path) -> list[Demonstration]:
    """Read a DEMOS file.

    Raises:
        GrammarError: the file is missing, unreadable or empty.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise GrammarError(
            f"{path}: cannot read demonstrations ({error.strerror or error})"
        ) from None
    return parse_demos(text, str(path))


def format_demos(demos: Iterable[Iterable[str]]) -> str:
    """Demonstrations in the DEMOS format."""
    return "".join(" ".join(demo) + "\n" for demo in demos)
