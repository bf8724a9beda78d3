"""Reading and writing the user's text files (grammars, DEMOS, follow relations, traces).

Reading: a file larger than ``MPGRAMMAR_MAX_FILE_BYTES`` (:mod:`mpgrammar.limits`) is refused
before it is read; the text must be UTF-8; a UTF-8 byte-order mark at the very start (which
some Windows editors write) is dropped, so that it never becomes part of the first symbol.

Writing: every file is replaced atomically (:func:`mpgrammar.files.atomic_write`: a temporary
file in the same directory, ``fsync``, rename; removed on failure), and a trace is a
:class:`mpgrammar.files.LineLog` that always ends with a complete line. Errors name the file.
"""

from __future__ import annotations

from pathlib import Path

from grammar.errors import GrammarError
from mpgrammar.files import LineLog, read_bytes, write_text_atomic

BYTE_ORDER_MARK = "\ufeff"


def read_text_file(path: str | Path, what: str) -> str:
    """The UTF-8 text of ``path``, without a leading byte-order mark.

    Args:
        path: the file.
        what: what the file should hold, for the message (``"grammar"``, ``"demonstrations"``).

    Raises:
        GrammarError: ``path: cannot read grammar (No such file or directory)`` for a missing or
            unreadable file; ``path:line: not UTF-8 text (byte 0xff)`` for a binary one.
        LimitError: the file is larger than ``MPGRAMMAR_MAX_FILE_BYTES``.
    """
    path = Path(path)
    data = read_bytes(path, what, GrammarError)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        raise GrammarError(
            f"{path}:{line}: cannot read {what}: not UTF-8 text (byte 0x{data[error.start]:02x})"
        ) from None
    return text.removeprefix(BYTE_ORDER_MARK)


def write_text_file(path: str | Path, text: str, what: str) -> None:
    """Replace ``path`` by ``text`` (UTF-8) atomically.

    Raises:
        GrammarError: ``path: cannot write grammar (No space left on device)``; no temporary
            file is left behind.
    """
    write_text_atomic(path, text, GrammarError, what)


def open_trace(path: str | Path) -> LineLog:
    """A JSONL trace at ``path`` (truncated) that always ends with a complete line.

    Raises:
        GrammarError: the file cannot be created, or (from ``write_line``) a line cannot be
            written; the message names the file.
    """
    return LineLog(path, GrammarError, "trace")
