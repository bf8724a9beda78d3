"""Reading the user's text files (grammars, DEMOS, follow relations, traces) with clear errors."""

from __future__ import annotations

from pathlib import Path

from grammar.errors import GrammarError


def read_text_file(path: str | Path, what: str) -> str:
    """The UTF-8 text of ``path``.

    Args:
        path: the file.
        what: what the file should hold, for the message (``"grammar"``, ``"demonstrations"``).

    Raises:
        GrammarError: ``path: cannot read grammar (No such file or directory)`` for a missing or
            unreadable file; ``path:line: not UTF-8 text (byte 0xff)`` for a binary one.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise GrammarError(f"{path}: cannot read {what} ({error.strerror or error})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        raise GrammarError(
            f"{path}:{line}: cannot read {what}: not UTF-8 text (byte 0x{data[error.start]:02x})"
        ) from None
