"""The exception a user sees when an agent's input (grammar, model file, env) is at fault, and
the JSON metadata every saved agent keeps beside its files."""

import json
import os
import tempfile
from pathlib import Path
from typing import Any


class AgentError(ValueError):
    """Bad agent input: the message names the file, primitive or option at fault."""


def read_saved_metadata(path: Path, what: str, format_name: str, version: int) -> dict[str, Any]:
    """The JSON metadata a saved agent keeps beside its files, checked for format and version.

    Args:
        path: the metadata file (``agent.json``, ``policy.json``).
        what: what is being read, for messages ("gating agent", "PCFG policy").
        format_name: the expected ``"format"`` entry.
        version: the expected ``"version"`` entry.

    Raises:
        AgentError: naming ``path``: missing, unreadable, not JSON, or another format/version.
    """
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as error:
        raise AgentError(f"{path}: cannot read {what} ({error})") from None
    if (
        not isinstance(meta, dict)
        or meta.get("format") != format_name
        or meta.get("version") != version
    ):
        raise AgentError(f"{path}: not a {format_name} v{version} file")
    return meta


def write_saved_metadata(path: Path, meta: dict[str, Any]) -> None:
    """Write a saved agent's JSON metadata atomically (a temporary file in the same folder,
    then renamed over ``path``), so a reader never sees half a file."""
    write_atomically(path, json.dumps(meta, indent=2) + "\n")


def write_atomically(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data.encode("utf-8") if isinstance(data, str) else data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def check_file_size(path: Path, limit_bytes: int, what: str) -> None:
    """Refuse to read a file larger than ``limit_bytes`` (before any work starts).

    Raises:
        AgentError: naming ``path``: missing, or larger than the limit.
    """
    try:
        size = path.stat().st_size
    except OSError as error:
        raise AgentError(f"{path}: cannot read {what} ({error})") from None
    if size > limit_bytes:
        raise AgentError(f"{path}: {what} of {size} bytes exceeds the limit of {limit_bytes}")
