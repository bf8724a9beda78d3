"""Executing primitives in physics: control trajectories tracked by the Panda's position actuators.

A primitive is run as a precomputed array of actuator targets, one row per control update:
``data.ctrl[:] = row`` then ``mujoco.mj_step(model, data, nstep=CONTROL_STEPS)``. The Python work
per control update is one row copy, so executing a primitive costs little more than its physics
steps (see ``experiments/benchmarks/primitives.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError
from envs.scenes import CONTROL_STEPS, Scene
from primitives.library import Primitive, PrimitiveLibrary

#: Columns of a control row: 7 arm joint targets (rad), then the two finger targets (m).
N_CONTROLS = 9


def track(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    controls: NDArray[np.float64],
    states: NDArray[np.float64] | None = None,
    arm_qpos_adr: NDArray[np.int64] | None = None,
) -> int:
    """Apply each control row for ``CONTROL_STEPS`` physics steps.

    Args:
        controls: (n_updates, 9) actuator targets.
        states: optional (n_updates, 8) output: the robot state after each update (arm qpos at
            ``arm_qpos_adr``, commanded gripper opening).
        arm_qpos_adr: (7,) qpos addresses of the arm joints; needed with ``states``.

    Returns:
        The number of physics steps taken.
    """
    ctrl = data.ctrl
    if states is None:
        for row in controls:
            ctrl[:] = row
            mujoco.mj_step(model, data, nstep=CONTROL_STEPS)
    else:
        qpos = data.qpos
        for i, row in enumerate(controls):
            ctrl[:] = row
            mujoco.mj_step(model, data, nstep=CONTROL_STEPS)
            states[i, :7] = qpos[arm_qpos_adr]
            states[i, 7] = row[7] + row[8]
    return len(controls) * CONTROL_STEPS


def arm_controls(arm_targets: NDArray[np.float64], gripper_m: float) -> NDArray[np.float64]:
    """(n, 9) control rows moving the arm through ``arm_targets`` (n, 7), gripper held."""
    controls = np.empty((len(arm_targets), N_CONTROLS))
    controls[:, :7] = arm_targets
    controls[:, 7:] = 0.5 * gripper_m
    return controls


def gripper_controls(
    gripper_targets_m: NDArray[np.float64], arm_qpos: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(n, 9) control rows moving the gripper through ``gripper_targets_m`` (n,), arm held."""
    controls = np.empty((len(gripper_targets_m), N_CONTROLS))
    controls[:, :7] = arm_qpos
    controls[:, 7] = controls[:, 8] = 0.5 * np.clip(gripper_targets_m, 0.0, 0.08)
    return controls


@dataclass(frozen=True, slots=True)
class ExecutionResult:
    """What executing one primitive did.

    Attributes:
        physics_steps: ``mj_step`` calls made (control updates x ``CONTROL_STEPS``).
    """

    physics_steps: int


def plan_primitive(scene: Scene, primitive: Primitive) -> NDArray[np.float64]:
    """(n_updates, 9) control rows of ``primitive`` from the scene's current robot state.

    The ProMP is conditioned on the current state at phase 0 and its mean is sampled at the
    control rate over the ProMP's duration; the first sample (the current state) is dropped.
    Arm primitives hold the gripper command; hand primitives hold the arm at its current target.
    """
    state = scene.robot_state()
    promp = primitive.promp.condition_on_start(state[primitive.dofs])
    n_steps = max(2, round(promp.duration_s / scene.control_dt) + 1)
    targets = promp.trajectory(n_steps)[1:]
    if primitive.kind == "arm":
        return arm_controls(targets, state[7])
    return gripper_controls(targets[:, 0], scene.data.ctrl[:7].copy())


def execute_primitive(scene: Scene, primitive: Primitive) -> ExecutionResult:
    """Run ``primitive`` in physics from the current state, then the scene's task hook.

    Deterministic: no randomness is involved. The caller checks ``data.warning`` / NaNs.
    """
    steps = track(scene.model, scene.data, plan_primitive(scene, primitive))
    scene.after_primitive(primitive.name)
    return ExecutionResult(steps)


class PrimitiveExecutor:
    """Runs the primitives of a library in a scene.

    Each primitive's ProMP is conditioned on the current robot state at phase 0 and its mean is
    tracked for the ProMP's duration: arm primitives move the seven arm joints with the gripper
    command held, hand primitives move the gripper with the arm held at its current target.

    Args:
        scene: the scene to act in (its model and data are used in place).
        library: the task's primitive library (``primitives.library.PrimitiveLibrary``).
    """

    def __init__(self, scene: Scene, library: PrimitiveLibrary) -> None:
        self.scene = scene
        self.library = library
        self.control_dt = scene.control_dt

    def primitive(self, name: str) -> Primitive:
        if name not in self.library:
            raise EnvError(
                f"unknown primitive {name!r} (library has {', '.join(self.library.names)})"
            )
        return self.library[name]

    def plan(self, name: str) -> NDArray[np.float64]:
        """(n_updates, 9) control rows of primitive ``name`` from the current state."""
        return plan_primitive(self.scene, self.primitive(name))

    def execute(self, name: str) -> int:
        """Run primitive ``name`` in physics, then the scene's ``after_primitive`` hook.

        Returns:
            The number of physics steps taken.
        """
        return execute_primitive(self.scene, self.primitive(name)).physics_steps
