"""Policy weights on disk: a ``torch.save`` of a ``state_dict``, read back without unpickling
anything but tensors (``torch.load(weights_only=True)``), after a size check
(``mpgrammar.limits.MAX_ARRAY_BYTES``, from the archive's headers)."""

from __future__ import annotations

import pickle
import zipfile
from pathlib import Path

import torch

from agents.errors import AgentError
from mpgrammar.limits import MAX_ARRAY_BYTES


def read_state_dict(path: Path) -> dict[str, torch.Tensor]:
    """A ``state_dict`` read with ``torch.load(weights_only=True)``, after a size check."""
    try:
        with zipfile.ZipFile(path) as archive:
            size = sum(member.file_size for member in archive.infolist())
    except FileNotFoundError:
        raise AgentError(f"{path}: no such policy weights file") from None
    except (OSError, zipfile.BadZipFile, ValueError, EOFError) as error:
        reason = getattr(error, "strerror", None) or error
        raise AgentError(f"{path}: not a readable policy weights file ({reason})") from None
    MAX_ARRAY_BYTES.check(size, str(path), "policy weights")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        raise AgentError(
            f"{path}: not a policy weights file: it holds pickled objects other than tensors "
            "(refused, nothing of it was run)"
        ) from None
    except Exception as error:  # whatever a corrupt or crafted file makes torch raise
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise AgentError(f"{path}: not a readable policy weights file ({first[:160]})") from None
    if not isinstance(state, dict) or not all(
        isinstance(key, str) and isinstance(value, torch.Tensor) for key, value in state.items()
    ):
        raise AgentError(f"{path}: not a policy state_dict (names to tensors)")
    return state
