"""The flat observation vector of the primitive-level tasks: named fields, slices and bounds.

Pure numpy and Gymnasium, no MuJoCo: a task's physics env (``envs.base.PrimitiveEnv``) and its
physics-free twin (``envs.symbolic.SymbolicEnv``) build the same layout from the same fields,
so both have one observation space, and write its symbolic fields with the same function (the
task's ``encode_symbolic`` beside its layout in ``envs/<task>/observation.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from primitives.hand import GRIPPER_OPEN_M


class ObservationLayout:
    """Names, slices and bounds of the entries of a flat observation vector.

    Args:
        fields: ``(name, size, low, high)`` in observation order; every entry of a field has
            the bounds ``low``..``high``. Observations are clipped to the bounds, so they always
            lie in the observation space (the bounds are generous: only a broken simulation
            reaches them).
    """

    def __init__(self, fields: Sequence[tuple[str, int, float, float]]) -> None:
        self.slices: dict[str, slice] = {}
        lows, highs = [], []
        start = 0
        for name, size, low, high in fields:
            self.slices[name] = slice(start, start + size)
            lows.append(np.full(size, low))
            highs.append(np.full(size, high))
            start += size
        self.size = start
        self.low = np.concatenate(lows)
        self.high = np.concatenate(highs)

    def __getitem__(self, name: str) -> slice:
        return self.slices[name]

    def names(self) -> tuple[str, ...]:
        """The field names in observation order."""
        return tuple(self.slices)

    def space(self) -> gym.spaces.Box:
        """The ``Box`` of the observations."""
        return gym.spaces.Box(self.low, self.high, dtype=np.float64)


#: Bounds of observed positions (m), joint angles (rad) and joint speeds (rad/s).
POSITION_BOUND_M = 5.0
ANGLE_BOUND_RAD = 2 * np.pi
SPEED_BOUND = 100.0


def robot_fields() -> list[tuple[str, int, float, float]]:
    """The observation fields every task starts with (see ``PrimitiveEnv._robot_obs``)."""
    return [
        ("arm_qpos", 7, -ANGLE_BOUND_RAD, ANGLE_BOUND_RAD),
        ("arm_qvel", 7, -SPEED_BOUND, SPEED_BOUND),
        ("gripper_opening", 1, 0.0, 2 * GRIPPER_OPEN_M),
        ("gripper_command", 1, 0.0, 2 * GRIPPER_OPEN_M),
    ]


def pose_field(name: str, n_objects: int = 1) -> tuple[str, int, float, float]:
    """A field of object poses: per object its position (m) and unit quaternion."""
    return (name, 7 * n_objects, -POSITION_BOUND_M, POSITION_BOUND_M)


def flag_field(name: str, size: int) -> tuple[str, int, float, float]:
    """A field of 0/1 flags (or fractions)."""
    return (name, size, 0.0, 1.0)
