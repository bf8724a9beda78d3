"""The metadata file every saved agent keeps beside its files: its writer and its reader.

A saved agent is a directory with ``agent.json`` (``format``, ``version``, ``agent`` = the kind's
name in ``agents.registry``, and the kind's own entries) and the files it names, each given
relative to the directory.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from agents.errors import AgentError

METADATA_FILE = "agent.json"


def write_metadata(
    directory: Path, format_name: str, version: int, kind: str, **entries: Any
) -> Path:
    """Write ``directory/agent.json`` (atomically); returns its path."""
    meta = {"format": format_name, "version": version, "agent": kind, **entries}
    path = directory / METADATA_FILE
    write_atomically(path, json.dumps(meta, indent=2) + "\n")
    return path


def write_atomically(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename, so a
    reader never sees half a file."""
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


def read_metadata(directory: Path, what: str, format_name: str, version: int) -> dict[str, Any]:
    """The metadata of the agent saved in ``directory``, checked for format and version.

    Args:
        directory: the saved agent's directory.
        what: what is being read, for messages ("gating agent", "PCFG policy").
        format_name: the expected ``"format"`` entry.
        version: the expected ``"version"`` entry.

    Raises:
        AgentError: naming the file: missing, unreadable, not JSON, or another format/version.
    """
    meta = _read(directory / METADATA_FILE, what)
    if meta.get("format") != format_name or meta.get("version") != version:
        raise AgentError(f"{directory / METADATA_FILE}: not a {format_name} v{version} file")
    return meta


def saved_kind(directory: str | Path) -> str:
    """The agent kind's name recorded in ``directory/agent.json``.

    Raises:
        AgentError: the file is missing, unreadable, or names no kind.
    """
    path = Path(directory) / METADATA_FILE
    kind = _read(path, "saved agent").get("agent")
    if not isinstance(kind, str):
        raise AgentError(f"{path}: names no agent kind")
    return kind


def _read(path: Path, what: str) -> dict[str, Any]:
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as error:
        raise AgentError(f"{path}: cannot read {what} ({error})") from None
    if not isinstance(meta, dict):
        raise AgentError(f"{path}: not an agent metadata file")
    return meta
