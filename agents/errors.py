"""The exception a user sees when an agent's input (grammar, model file, env) is at fault."""

import json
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
