"""Where the object of a contextual primitive waits: a scene's ``supplies`` name its contexts.

A scene lists one :class:`Supply` per contextual primitive (``Scene.supplies``); the context of
the primitive is then the xy of the body waiting there (``envs.contexts.scene_context``), and
its yaw for an object a scene turns at random (``with_yaw``: the v1 toolbox's boards).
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
        with_yaw: the context also holds the object's turn about the vertical
            (``{name}.yaw``, rad, :func:`half_turn_yaw`), for an object placed at a random yaw.
    """

    name: str
    primitive: str
    nominal_xy: Callable[[Any], NDArray[np.float64]]
    body: Callable[[Any], str]
    with_yaw: bool = False

    @property
    def context_names(self) -> tuple[str, ...]:
        """The names of the context entries."""
        names = (f"{self.name}.x", f"{self.name}.y")
        return (*names, f"{self.name}.yaw") if self.with_yaw else names

    def context(self, scene: Any) -> NDArray[np.float64]:
        """The context in a scene now: (2,) the xy (m, world) of the body waiting here, and its
        yaw (rad, :func:`half_turn_yaw`) after them for a supply ``with_yaw``."""
        body = self.body(scene)
        xy = scene.body_position(body)[:2]
        if not self.with_yaw:
            return xy
        return np.append(xy, half_turn_yaw(scene.data.xmat[scene.model.body(body).id]))


def half_turn_yaw(rotation: NDArray[np.float64]) -> float:
    """The turn about the vertical (rad, in [-pi/2, pi/2)) of a body whose shape a half turn
    maps onto itself (a box), from its (9,) or (3, 3) world rotation matrix."""
    matrix = np.asarray(rotation).reshape(3, 3)
    yaw = float(np.arctan2(matrix[1, 0], matrix[0, 0]))
    return (yaw + np.pi / 2) % np.pi - np.pi / 2
