"""Fixtures shared by the env tests."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from envs.executor import arm_controls, conditioned_targets, gripper_controls
from envs.scenes import Scene
from primitives.library import Primitive


def _plan_primitive_exact(
    scene: Scene, primitive: Primitive, context: ArrayLike | None = None
) -> NDArray[np.float64]:
    """(n_updates, 9) control rows of ``primitive`` from the scene's current robot state,
    computed directly: the ProMP (conditioned on ``context`` first, for a contextual primitive)
    conditioned on the current state at phase 0 and on the demonstrated end state at phase 1,
    its mean sampled at the control rate; arm primitives hold the gripper command, hand
    primitives the arm at its current target. The reference that ``plan_primitive``'s affine
    plan must equal."""
    state = scene.robot_state()
    start = state[primitive.dofs]
    targets = conditioned_targets(primitive, start, scene.control_dt, context)
    if primitive.kind == "arm":
        return arm_controls(start, targets, state[7], scene.arm_lead_s, scene.control_dt)
    return gripper_controls(targets[:, 0], scene.data.ctrl[:7].copy())


@pytest.fixture
def plan_primitive_exact() -> Callable[..., NDArray[np.float64]]:
    """The direct computation of ``envs.executor.plan_primitive``'s control rows."""
    return _plan_primitive_exact
