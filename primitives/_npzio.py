"""Reading and writing npz files with a JSON header and a format version (no pickle)."""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from primitives.errors import PrimitiveError

HEADER_KEY = "header"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_npz(
    path: str | os.PathLike[str], header: Mapping[str, Any], arrays: Mapping[str, NDArray]
) -> None:
    """Write ``arrays`` and a JSON ``header`` to exactly ``path`` (atomically, via a temp file).

    Args:
        path: the target file; no ``.npz`` suffix is added.
        header: JSON-serialisable metadata, including ``format`` and ``version``.
        arrays: named float arrays.
    """
    target = Path(path)
    payload: dict[str, NDArray] = {HEADER_KEY: np.array(json.dumps(dict(header)))}
    for key, value in arrays.items():
        if key == HEADER_KEY:
            raise PrimitiveError(f"{target}: array name {HEADER_KEY!r} is reserved")
        payload[key] = np.asarray(value)
    fd, tmp = tempfile.mkstemp(dir=target.parent if str(target.parent) else ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, **payload)  # type: ignore[arg-type]
        # mkstemp creates 0600; shipped files must be readable by others, as open() would make them.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def read_npz(
    path: str | os.PathLike[str], file_format: str, versions: tuple[int, ...]
) -> tuple[dict[str, Any], dict[str, NDArray]]:
    """Read a file written by :func:`write_npz`, checking its format name and version.

    Args:
        path: the file to read.
        file_format: the expected ``format`` entry of the header.
        versions: the supported ``version`` entries of the header.

    Returns:
        The header and all arrays (loaded into memory).

    Raises:
        PrimitiveError: naming ``path`` if it is missing, truncated, not such a file, or of
            another version.
    """
    source = Path(path)
    if not source.exists():
        raise PrimitiveError(f"{source}: no such {file_format} file")
    if not source.is_file():
        raise PrimitiveError(f"{source}: not a {file_format} file (not a regular file)")
    if not zipfile.is_zipfile(source):
        # np.load would try to unpickle it and complain about pickled data.
        raise PrimitiveError(
            f"{source}: not a readable {file_format} file (truncated, or not an npz archive)"
        )
    try:
        with np.load(source, allow_pickle=False) as data:
            arrays = {key: np.array(data[key]) for key in data.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as error:
        raise PrimitiveError(
            f"{source}: not a readable {file_format} file (truncated or corrupt npz: {error})"
        ) from error
    if HEADER_KEY not in arrays:
        raise PrimitiveError(f"{source}: not a {file_format} file (no {HEADER_KEY!r} entry)")
    try:
        header = json.loads(str(arrays.pop(HEADER_KEY)))
    except json.JSONDecodeError as error:
        raise PrimitiveError(f"{source}: corrupt header ({error})") from error
    if not isinstance(header, dict) or header.get("format") != file_format:
        found = header.get("format") if isinstance(header, dict) else None
        raise PrimitiveError(f"{source}: not a {file_format} file (format {found!r})")
    version = header.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version not in versions:
        readable = ", ".join(str(v) for v in versions)
        raise PrimitiveError(
            f"{source}: {file_format} version {version!r} is not supported "
            f"(this mpgrammar reads version {readable})"
        )
    return header, arrays
