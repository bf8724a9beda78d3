"""Reading and writing npz files with a JSON header and a format version (no pickle).

Reading checks before it loads any array (:func:`check_npz_members`): the archive's members
must all be ``.npy`` arrays whose uncompressed sizes, from the zip headers, add up to at most
``MPGRAMMAR_MAX_ARRAY_BYTES`` (:mod:`mpgrammar.limits`); each array's own header must declare a
numeric dtype (the JSON header entry a string) and no more data than its member holds. So a zip
bomb or a string array is refused by name before it takes memory.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mpgrammar.errors import MPGrammarError
from mpgrammar.files import parse_json
from mpgrammar.limits import MAX_ARRAY_BYTES
from primitives.errors import PrimitiveError

HEADER_KEY = "header"
NUMERIC_KINDS = "biuf"  # bool, signed and unsigned integers, floats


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
            handle.flush()
            os.fsync(handle.fileno())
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
        check_npz_members(source, file_format)
        with np.load(source, allow_pickle=False) as data:
            arrays = {key: np.array(data[key]) for key in data.files}
    except MPGrammarError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError, ValueError) as error:
        raise PrimitiveError(
            f"{source}: not a readable {file_format} file (truncated or corrupt npz: {error})"
        ) from None
    except KeyError as error:
        raise PrimitiveError(
            f"{source}: not a readable {file_format} file (corrupt npz: {error})"
        ) from None
    if HEADER_KEY not in arrays:
        raise PrimitiveError(f"{source}: not a {file_format} file (no {HEADER_KEY!r} entry)")
    header = parse_json(str(arrays.pop(HEADER_KEY)), f"{source}: header", PrimitiveError)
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


def check_npz_members(source: Path, file_format: str) -> None:
    """Check an npz archive's members from their headers, before any array is read.

    Raises:
        LimitError: the arrays' uncompressed sizes add up to more than
            ``MPGRAMMAR_MAX_ARRAY_BYTES``.
        PrimitiveError: a member that is not an ``.npy`` array, an array of a non-numeric dtype
            (other than the string header), or an array header declaring more data than its
            member holds.
        zipfile.BadZipFile, ValueError, EOFError: a corrupt archive (the caller names the file).
    """
    with zipfile.ZipFile(source) as archive:
        members = archive.infolist()
        MAX_ARRAY_BYTES.check(
            sum(member.file_size for member in members), str(source), "npz arrays"
        )
        for member in members:
            name = member.filename
            if not name.endswith(".npy"):
                raise PrimitiveError(f"{source}: not a {file_format} file (member {name!r})")
            with archive.open(member) as handle:
                version = np.lib.format.read_magic(handle)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(handle)
                else:
                    shape, _, dtype = np.lib.format.read_array_header_2_0(handle)
                header_bytes = handle.tell()
            key = name[: -len(".npy")]
            wanted = "U" if key == HEADER_KEY else NUMERIC_KINDS
            if dtype.kind not in wanted or dtype.hasobject:
                expected = "a string" if key == HEADER_KEY else "numbers"
                raise PrimitiveError(
                    f"{source}: array {key!r} holds {dtype} values, expected {expected}"
                )
            declared = math.prod(shape) * dtype.itemsize
            if declared > member.file_size - header_bytes:
                raise PrimitiveError(
                    f"{source}: array {key!r} declares {declared} bytes, its member holds "
                    f"{member.file_size - header_bytes}"
                )
