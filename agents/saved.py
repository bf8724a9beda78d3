"""The metadata file every saved agent keeps beside its files: its writer and its reader.

A saved agent is a directory with ``agent.json`` (``format``, ``version``, ``agent`` = the kind's
name in ``agents.registry``, and the kind's own entries) and the files it names, each given
relative to the directory.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from agents.errors import AgentError

METADATA_FILE = "agent.json"


def write_metadata(
    directory: Path, format_name: str, version: int, kind: str, **entries: Any
) -> Path:
    """Write ``directory/agent.json``; returns its path."""
    meta = {"format": format_name, "version": version, "agent": kind, **entries}
    path = directory / METADATA_FILE
    path.write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    return path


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
