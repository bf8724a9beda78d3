"""A demonstrated execution of one primitive: the data a library is learned from."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from primitives._arrays import frozen_array
from primitives.errors import PrimitiveError
from primitives.hand import ARM_DOFS


@dataclass(frozen=True, slots=True, eq=False)
class Segment:
    """One demonstrated execution of a primitive, cut from a recorded task demonstration.

    Args:
        qpos: (n_steps, 7) arm joint positions (rad), sampled uniformly in time.
        gripper: (n_steps,) or (n_steps, 1) gripper opening (m); stored as (n_steps,).
        duration_s: time from the first to the last sample, > 0.
        context: (n_context,) the context observed when the execution started (the pose of the
            object the primitive acts on, see ``primitives.contextual``), or None.
    """

    qpos: NDArray[np.float64]
    gripper: NDArray[np.float64]
    duration_s: float
    context: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        qpos = frozen_array(self.qpos)
        gripper = frozen_array(self.gripper)
        if gripper.ndim == 2 and gripper.shape[1] == 1:
            gripper = gripper[:, 0]
        if qpos.ndim != 2 or qpos.shape[1] != ARM_DOFS or qpos.shape[0] < 2:
            raise PrimitiveError(
                f"segment qpos must be (n_steps >= 2, {ARM_DOFS}), got {qpos.shape}"
            )
        if gripper.shape != (qpos.shape[0],):
            raise PrimitiveError(
                f"segment gripper must be ({qpos.shape[0]},) like qpos, got {gripper.shape}"
            )
        if not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(gripper))):
            raise PrimitiveError("segment has non-finite values")
        if not self.duration_s > 0:
            raise PrimitiveError(f"segment duration_s must be positive, got {self.duration_s}")
        object.__setattr__(self, "qpos", qpos)
        object.__setattr__(self, "gripper", gripper)
        if self.context is not None:
            context = frozen_array(self.context)
            if context.ndim != 1 or not context.size or not np.all(np.isfinite(context)):
                raise PrimitiveError(
                    f"segment context must be a non-empty finite vector, got {context.shape}"
                )
            object.__setattr__(self, "context", context)

    def state(self, step: int) -> NDArray[np.float64]:
        """The (8,) robot state ``[qpos[step], gripper[step]]``."""
        return np.append(self.qpos[step], self.gripper[step])

    @property
    def start_state(self) -> NDArray[np.float64]:
        """The (8,) robot state at the first sample."""
        return self.state(0)

    @property
    def end_state(self) -> NDArray[np.float64]:
        """The (8,) robot state at the last sample."""
        return self.state(-1)
