"""Reading and writing a user's files safely: bounded reads, strict JSON, atomic writes.

- :func:`read_bytes` reads a file only when it is within ``MPGRAMMAR_MAX_FILE_BYTES``.
- :func:`parse_json` reads standard JSON only (no ``NaN``/``Infinity``, no integers of more than
  100 digits) nested at most ``MPGRAMMAR_MAX_JSON_DEPTH`` deep.
- :func:`atomic_write` writes a file through a temporary file in the same directory, flushed to
  disk (``fsync``) and renamed over the target, so that a reader sees the old file or the new
  one, never a part; on any failure the temporary file is removed and the error names the file.
- :class:`LineLog` appends lines to a log (a JSONL trace) so that the file always ends with a
  complete line: a write that fails (disk full) is cut back to the last complete line.

Each function takes the package's own error class (``GrammarError``, ``AgentError``, ...) so that
its messages are that package's. Standard library only.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO, Any

from mpgrammar.errors import MPGrammarError
from mpgrammar.limits import MAX_FILE_BYTES, MAX_JSON_DEPTH, LimitError

MAX_JSON_INTEGER_DIGITS = 100

ErrorClass = Callable[[str], MPGrammarError]


def _reason(error: OSError) -> str:
    return error.strerror or str(error)


def read_bytes(path: str | os.PathLike[str], what: str, error: ErrorClass) -> bytes:
    """The contents of ``path``, checked against ``MPGRAMMAR_MAX_FILE_BYTES`` before reading.

    Args:
        path: the file.
        what: what the file should hold, for messages (``"grammar"``).
        error: the exception class to raise.

    Raises:
        error: ``path: cannot read grammar (No such file or directory)``.
        LimitError: the file is larger than the limit.
    """
    source = Path(path)
    limit = MAX_FILE_BYTES.value
    try:
        with open(source, "rb") as handle:
            size = os.fstat(handle.fileno()).st_size
            MAX_FILE_BYTES.check(size, str(source), f"{what} file")
            data = handle.read(limit + 1)  # a file that grows while read, or a pipe
    except OSError as failure:
        raise error(f"{source}: cannot read {what} ({_reason(failure)})") from None
    MAX_FILE_BYTES.check(len(data), str(source), f"{what} file")
    return data


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def _parse_int(text: str) -> int:
    digits = len(text.lstrip("-"))
    if digits > MAX_JSON_INTEGER_DIGITS:
        raise ValueError(f"an integer of {digits} digits")
    return int(text)


def parse_json(text: str, source: str, error: ErrorClass) -> Any:
    """The value of the JSON document ``text``.

    Args:
        text: the document.
        source: the file, for messages.
        error: the exception class to raise.

    Raises:
        error: ``source:line: invalid JSON (reason)`` for malformed or non-standard JSON.
        LimitError: nested deeper than ``MPGRAMMAR_MAX_JSON_DEPTH``.
    """
    try:
        value = json.loads(text, parse_constant=_refuse_constant, parse_int=_parse_int)
    except json.JSONDecodeError as failure:
        raise error(f"{source}:{failure.lineno}: invalid JSON ({failure.msg})") from None
    except RecursionError:
        # Python's parser gives up near 1,000 levels, long before it could run out of memory.
        raise LimitError(
            f"{source}: JSON nested more than {MAX_JSON_DEPTH.value} levels deep exceeds the limit "
            f"(raise it with {MAX_JSON_DEPTH.variable}=N, up to about 900)"
        ) from None
    except ValueError as failure:
        raise error(f"{source}: invalid JSON ({failure})") from None
    MAX_JSON_DEPTH.check(json_depth(value), source, "JSON nesting")
    return value


def json_depth(value: Any) -> int:
    """How deeply ``value`` nests lists and dicts (a scalar: 0, ``[]``: 1, ``[[1]]``: 2)."""
    depth = 0
    level = [value]
    while True:
        containers = [item for item in level if isinstance(item, list | dict)]
        if not containers:
            return depth
        depth += 1
        level = [
            child
            for item in containers
            for child in (item.values() if isinstance(item, dict) else item)
        ]


@contextmanager
def atomic_write(
    path: str | os.PathLike[str], error: ErrorClass, what: str = "file", binary: bool = False
) -> Iterator[IO[Any]]:
    """A handle whose contents replace ``path`` atomically when the block ends without error.

    The temporary file lives in ``path``'s directory (a rename across file systems would not be
    atomic), is flushed and ``fsync``-ed before the rename, gets the permissions a plain
    ``open`` would give, and is removed on any failure.

    Args:
        path: the file to write.
        error: the exception class of a failed write (its message names ``path``).
        what: what the file holds, for messages.
        binary: a binary handle instead of UTF-8 text.

    Raises:
        error: ``path: cannot write grammar (No space left on device)``.
    """
    target = Path(path)
    directory = target.parent
    try:
        descriptor, temporary = tempfile.mkstemp(
            dir=directory, prefix=f".{target.name}.", suffix=".tmp"
        )
    except OSError as failure:
        raise error(f"{target}: cannot write {what} ({_reason(failure)})") from None
    try:
        mode = "wb" if binary else "w"
        encoding = None if binary else "utf-8"
        with os.fdopen(descriptor, mode, encoding=encoding, newline=None if binary else "") as out:
            yield out
            out.flush()
            os.fsync(out.fileno())
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, target)
    except OSError as failure:
        _remove(temporary)
        raise error(f"{target}: cannot write {what} ({_reason(failure)})") from None
    except BaseException:
        _remove(temporary)
        raise


def write_text_atomic(
    path: str | os.PathLike[str], text: str, error: ErrorClass, what: str = "file"
) -> None:
    """Write ``text`` (UTF-8) to ``path`` with :func:`atomic_write`."""
    with atomic_write(path, error, what) as out:
        out.write(text)


def _remove(path: str) -> None:
    with suppress(FileNotFoundError):
        os.unlink(path)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class LineLog:
    """An append-only log of lines that always ends with a complete line.

    Each :meth:`write_line` writes one line straight to the file (no buffer left behind) and
    flushes it. A write that fails part-way (disk full, file too large) is cut back to the end
    of the previous line before the error is raised, so that an interrupted or failed run leaves
    a file of whole lines.

    Args:
        path: the log, truncated when opened.
        error: the exception class of a failed write (its message names ``path``).
        what: what the file holds, for messages (``"trace"``).
    """

    def __init__(self, path: str | os.PathLike[str], error: ErrorClass, what: str = "log") -> None:
        self.path = Path(path)
        self.error = error
        self.what = what
        self.lines = 0
        self._offset = 0
        try:
            self._descriptor = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        except OSError as failure:
            raise error(f"{self.path}: cannot write {what} ({_reason(failure)})") from None

    def write_line(self, line: str) -> None:
        """Append ``line`` and a newline.

        Raises:
            error: the write failed; the file keeps its complete lines.
        """
        data = (line.rstrip("\n") + "\n").encode("utf-8")
        view = memoryview(data)
        try:
            while view:
                written = os.write(self._descriptor, view)
                view = view[written:]
        except OSError as failure:
            try:
                os.ftruncate(self._descriptor, self._offset)
                os.lseek(self._descriptor, self._offset, os.SEEK_SET)
            except OSError:
                pass
            raise self.error(
                f"{self.path}: cannot write {self.what} ({_reason(failure)}); it keeps its first "
                f"{self.lines} complete lines"
            ) from None
        self._offset += len(data)
        self.lines += 1

    def close(self) -> None:
        if self._descriptor >= 0:
            os.close(self._descriptor)
            self._descriptor = -1

    def __enter__(self) -> LineLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
