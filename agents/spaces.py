"""Gymnasium spaces as plain JSON, so that a saved agent's spaces need no pickle.

Only the spaces of the primitive-level tasks: ``Box`` (``shape``, ``dtype``, ``low``, ``high``;
infinite bounds written as the strings ``"inf"`` / ``"-inf"``, which JSON has no numbers for)
and ``Discrete`` (``n``, ``start``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.errors import AgentError

BOX_DTYPES = ("float32", "float64")


def space_to_json(space: gym.Space) -> dict[str, Any]:
    """``space`` as a JSON-ready dict.

    Raises:
        AgentError: a space other than ``Box`` or ``Discrete``.
    """
    if isinstance(space, gym.spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, gym.spaces.Box) and str(space.dtype) in BOX_DTYPES:
        return {
            "type": "Box",
            "shape": list(space.shape),
            "dtype": str(space.dtype),
            "low": [_bound(v) for v in space.low.reshape(-1).tolist()],
            "high": [_bound(v) for v in space.high.reshape(-1).tolist()],
        }
    raise AgentError(f"cannot save an agent whose space is {space} (Box or Discrete only)")


def space_from_json(data: dict[str, Any], where: str | Path) -> gym.Space:
    """Inverse of :func:`space_to_json`.

    Raises:
        AgentError: ``where: observation space: ...`` for anything of another shape or type.
    """
    kind = data.get("type")
    if kind == "Discrete" and set(data) == {"type", "n", "start"}:
        n, start = data["n"], data["start"]
        if _integer(n) and _integer(start) and n >= 1:
            return gym.spaces.Discrete(n, start=start)
    elif kind == "Box" and set(data) == {"type", "shape", "dtype", "low", "high"}:
        shape, dtype = data["shape"], data["dtype"]
        if (
            isinstance(shape, list)
            and all(_integer(n) and 0 < n <= 1 << 20 for n in shape)
            and dtype in BOX_DTYPES
            and math.prod(shape) <= 1 << 20
        ):
            low = _bounds(data["low"], math.prod(shape))
            high = _bounds(data["high"], math.prod(shape))
            if low is not None and high is not None and bool(np.all(low <= high)):
                return gym.spaces.Box(
                    low.reshape(shape).astype(dtype),
                    high.reshape(shape).astype(dtype),
                    dtype=np.dtype(dtype),
                )
    shown = repr(data) if len(repr(data)) <= 80 else repr(data)[:77] + "..."
    raise AgentError(f"{where}: not a space written by mpgrammar: {shown}")


def describe_space(space: gym.Space) -> str:
    """A short description: ``Box(49,) float64``, ``Discrete(7)``."""
    if isinstance(space, gym.spaces.Box):
        return f"Box{space.shape} {space.dtype}"
    if isinstance(space, gym.spaces.Discrete):
        return f"Discrete({space.n})"
    return type(space).__name__


def _bound(value: float) -> float | str:
    return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")


def _bounds(values: Any, size: int) -> np.ndarray | None:
    if not isinstance(values, list) or len(values) != size:
        return None
    out = []
    for value in values:
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if not number and value not in ("inf", "-inf"):
            return None
        out.append(float(value))
    return np.array(out, dtype=float)


def _integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)
