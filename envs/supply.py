"""Where the object of a contextual primitive waits: a scene's ``supplies`` name its contexts.

A scene lists one :class:`Supply` per contextual primitive (``Scene.supplies``); the context of
the primitive is then the xy of the body waiting there (``envs.contexts.scene_context``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Supply:
    """A place where an object waits for the contextual primitive that acts on it.

    Attributes:
        name: names the context entries (``{name}.x``, ``{name}.y``).
        primitive: the primitive that acts on the object there.
        nominal_xy: the place (xy, m) without jitter, in a scene.
        body: the body waiting there now, in a scene.
    """

    name: str
    primitive: str
    nominal_xy: Callable[[Any], NDArray[np.float64]]
    body: Callable[[Any], str]

    @property
    def context_names(self) -> tuple[str, str]:
        """The names of the context entries."""
        return (f"{self.name}.x", f"{self.name}.y")
