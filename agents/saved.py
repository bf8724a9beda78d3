"""The metadata file every saved agent keeps beside its files: its writer and its reader.

A saved agent is a directory with ``agent.json`` (``format``, ``version``, ``agent`` = the kind's
name in ``agents.registry``, and the kind's own entries) and the files it names, each given
relative to the directory.

Reading trusts nothing in the file: ``agent.json`` is standard JSON within the size and depth
limits of :mod:`mpgrammar.limits`, every entry is checked for its type (:func:`entry`), and a
file it names must stay inside the agent's directory (:func:`member_path`: no absolute path,
no ``..``, no symbolic link out), so that ``"grammar": "/etc/passwd"`` is refused without
reading it. Nothing is ever unpickled (see ``agents.gating`` for the SB3 weights).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from agents.errors import AgentError
from mpgrammar.files import atomic_write, parse_json, read_bytes, write_text_atomic

METADATA_FILE = "agent.json"


def write_metadata(
    directory: Path, format_name: str, version: int, kind: str, **entries: Any
) -> Path:
    """Write ``directory/agent.json`` atomically; returns its path."""
    meta = {"format": format_name, "version": version, "agent": kind, **entries}
    path = directory / METADATA_FILE
    write_text_atomic(path, json.dumps(meta, indent=2) + "\n", AgentError, "agent metadata")
    return path


def read_metadata(
    directory: Path, what: str, format_name: str, versions: int | tuple[int, ...]
) -> dict[str, Any]:
    """The metadata of the agent saved in ``directory``, checked for format and version.

    Args:
        directory: the saved agent's directory.
        what: what is being read, for messages ("gating agent", "PCFG policy").
        format_name: the expected ``"format"`` entry.
        versions: the readable ``"version"`` entries.

    Raises:
        AgentError: naming the file: missing, unreadable, not JSON, or another format/version.
    """
    readable = (versions,) if isinstance(versions, int) else versions
    path = directory / METADATA_FILE
    meta = _read(path, what)
    version = meta.get("version")
    if meta.get("format") != format_name or isinstance(version, bool) or version not in readable:
        shown = " or ".join(f"v{v}" for v in readable)
        raise AgentError(f"{path}: not a {format_name} {shown} file")
    return meta


def entry(meta: dict[str, Any], key: str, kind: type | tuple[type, ...], directory: Path) -> Any:
    """``meta[key]``, checked to be of ``kind`` (a bool is not an int here).

    Raises:
        AgentError: ``dir/agent.json: entry 'grammar' must be a string, got 42``.
    """
    path = directory / METADATA_FILE
    if key not in meta:
        raise AgentError(f"{path}: entry {key!r} is missing")
    value = meta[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if (isinstance(value, bool) and bool not in kinds) or not isinstance(value, kinds):
        names = " or ".join(_TYPE_NAMES.get(k, k.__name__) for k in kinds)
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
        raise AgentError(f"{path}: entry {key!r} must be {names}, got {shown}")
    return value


_TYPE_NAMES = {str: "a string", int: "an integer", float: "a number", bool: "true or false"}
_TYPE_NAMES.update({list: "a list", dict: "an object"})


def member_path(meta: dict[str, Any], key: str, directory: Path) -> Path:
    """The file named by ``meta[key]``, which must be a relative path inside ``directory``.

    Raises:
        AgentError: not a string, an absolute path, or a path that leaves the directory
            (``..`` or a symbolic link pointing out); the file itself is not opened.
    """
    name = entry(meta, key, str, directory)
    problem = f"{directory / METADATA_FILE}: entry {key!r} must name a file inside {directory}"
    if not name or Path(name).is_absolute() or "\x00" in name:
        raise AgentError(f"{problem}, got {name!r}")
    base = directory.resolve()
    target = (base / name).resolve()
    if not target.is_relative_to(base) or target == base:
        raise AgentError(f"{problem}, got {name!r}")
    return directory / name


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
    data = read_bytes(path, what, AgentError)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise AgentError(f"{path}: cannot read {what} (not UTF-8 text)") from None
    meta = parse_json(text, str(path), AgentError)
    if not isinstance(meta, dict):
        raise AgentError(f"{path}: not an agent metadata file")
    return meta


def write_atomically(path: Path, data: str | bytes, what: str = "agent file") -> None:
    """Write ``data`` (UTF-8 text or bytes) to ``path`` atomically (``mpgrammar.files``)."""
    with atomic_write(path, AgentError, what, binary=isinstance(data, bytes)) as out:
        out.write(data)
