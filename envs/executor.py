"""Executing primitives in physics: control trajectories tracked by the Panda's position actuators.

A primitive is run as a precomputed array of actuator targets, one row per control update:
``data.ctrl[:] = row`` then ``mujoco.mj_step(model, data, nstep=CONTROL_STEPS)``. The Python work
per control update is one row copy, so executing a primitive costs little more than its physics
steps (see ``experiments/benchmarks/primitives.py``).

A contextual primitive (``primitives.contextual``) is planned in a context passed explicitly
(``context=``, e.g. the pose of the object it acts on, from ``envs.contexts``): its ProMP and
the end state it aims at are conditioned on that context before the start and end conditioning.
Without a context (``None``, the default) a contextual primitive runs its marginal ProMP, and a
non-contextual primitive runs exactly as before; a context for a primitive that takes none is an
error.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs.errors import EnvError
from envs.scenes import CONTROL_STEPS, Scene
from primitives.hand import GRIPPER_CLOSED_M, GRIPPER_OPEN_M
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


def arm_controls(
    start_qpos: NDArray[np.float64],
    arm_targets: NDArray[np.float64],
    gripper_m: float,
    lead_s: NDArray[np.float64],
    control_dt: float,
) -> NDArray[np.float64]:
    """(n, 9) control rows moving the arm through ``arm_targets`` (n, 7), gripper held.

    The joints' viscous damping makes a position servo lag a moving target by ``damping / kp``
    seconds; each target is led by that time along the path's velocity (finite differences from
    ``start_qpos``), so the joints follow the path itself instead of a delayed copy of it.

    Args:
        start_qpos: (7,) the arm's current joint positions (the path's sample before the first).
        arm_targets: (n, 7) joint positions, one per control update.
        gripper_m: gripper opening held during the motion.
        lead_s: (7,) per-joint lag ``damping / kp`` (``Scene.arm_lead_s``).
        control_dt: seconds between control updates.
    """
    path = np.vstack([start_qpos, arm_targets])
    velocity = np.gradient(path, control_dt, axis=0)
    velocity[-1] = 0.0  # the path ends at rest: no lead beyond its final point
    controls = np.empty((len(arm_targets), N_CONTROLS))
    controls[:, :7] = path[1:] + lead_s * velocity[1:]
    controls[:, 7:] = 0.5 * gripper_m
    return controls


def gripper_controls(
    gripper_targets_m: NDArray[np.float64], arm_qpos: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(n, 9) control rows moving the gripper through ``gripper_targets_m`` (n,), arm held."""
    controls = np.empty((len(gripper_targets_m), N_CONTROLS))
    controls[:, :7] = arm_qpos
    controls[:, 7] = controls[:, 8] = 0.5 * np.clip(
        gripper_targets_m, GRIPPER_CLOSED_M, GRIPPER_OPEN_M
    )
    return controls


@dataclass(frozen=True, slots=True)
class ExecutionResult:
    """What executing one primitive did.

    Attributes:
        physics_steps: ``mj_step`` calls made (control updates x ``CONTROL_STEPS``).
    """

    physics_steps: int


def _targets_from_start(
    scene: Scene,
    primitive: Primitive,
    start: NDArray[np.float64],
    context: ArrayLike | None = None,
) -> NDArray[np.float64]:
    return conditioned_targets(primitive, start, scene.control_dt, context)


def conditioned_targets(
    primitive: Primitive,
    start: NDArray[np.float64],
    control_dt: float,
    context: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """(n_updates, n_dofs) mean positions of the ProMP conditioned on ``start`` and its end.

    One sample per control update of ``control_dt`` seconds over the ProMP's duration, the
    start itself (phase 0) excluded.

    Phase 0 is conditioned on ``start`` exactly, phase 1 on the primitive's demonstrated end
    state distribution (its mean, with its covariance as the observation noise): from a start
    the demonstrations never saw, conditioning on the start alone moves the end too (through
    learned start-goal correlations), and repeated primitives drift away. The end is observed
    with its demonstrated covariance rather than exactly: an exact end lost toolbox replays
    (the README's "Primitives" gives the replays measured).
    In a context, both the ProMP and the end distribution are the context-conditioned ones.
    """
    dofs = primitive.dofs
    end = primitive.end_given(context)
    promp = (
        primitive.promp_given(context)
        .condition_on_start(start)
        .condition(1.0, end.mean[dofs], end.cov[dofs, dofs])
    )
    n_steps = max(2, round(promp.duration_s / control_dt) + 1)
    return promp.trajectory(n_steps)[1:]


def _rows_from_start(
    scene: Scene,
    primitive: Primitive,
    start: NDArray[np.float64],
    state: NDArray[np.float64],
    context: ArrayLike | None = None,
) -> NDArray[np.float64]:
    targets = _targets_from_start(scene, primitive, start, context)
    if primitive.kind == "arm":
        return arm_controls(start, targets, state[7], scene.arm_lead_s, scene.control_dt)
    return gripper_controls(targets[:, 0], scene.data.ctrl[:7].copy())


@dataclass(frozen=True, slots=True)
class _AffinePlan:
    """Control rows as an affine function of the start state and the context:
    ``base + gains @ (start - origin) + context_gains @ (context - context_origin)``.

    Gaussian conditioning of a ProMP's mean on its phase-0 position is linear in that position
    (the phase-1 observation of the end is the same for every start), and so are sampling the
    mean, differencing it and adding the servo lead; only the columns that a primitive holds
    (the gripper for arm primitives, the arm for hand primitives) and the gripper's range clip
    are applied per execution. In a context, the conditioned weight mean and end mean are affine
    in the context and the covariances do not depend on it, so the rows are affine in both.
    """

    primitive: Primitive
    origin: NDArray[np.float64]  # (d,)
    base: NDArray[np.float64]  # (n_updates, k) the primitive's own columns
    gains: NDArray[np.float64]  # (n_updates, k, d)
    context_origin: NDArray[np.float64]  # (c,); (0,) for a plan without context
    context_gains: NDArray[np.float64]  # (n_updates, k, c)


_PLANS: dict[tuple[int, bool, float, bytes], _AffinePlan] = {}


def _affine_plan(scene: Scene, primitive: Primitive, in_context: bool) -> _AffinePlan:
    key = (id(primitive), in_context, scene.control_dt, scene.arm_lead_s.tobytes())
    plan = _PLANS.get(key)
    if plan is not None and plan.primitive is primitive:
        return plan
    origin = primitive.start.mean[primitive.dofs].copy()
    context_origin = (
        primitive.context.mean.copy()
        if in_context and primitive.context is not None
        else np.zeros(0)
    )
    state = np.zeros(8)

    def own_columns(
        start: NDArray[np.float64], context: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        given = context if in_context else None
        if primitive.kind == "arm":
            return _rows_from_start(scene, primitive, start, state, given)[:, :7]
        # The raw (unclipped) gripper targets: the range clip is applied per execution.
        return _targets_from_start(scene, primitive, start, given)

    def differences(
        point: NDArray[np.float64], at: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    ) -> NDArray[np.float64]:
        steps = [at(point + np.eye(len(point))[i]) - base for i in range(len(point))]
        return np.stack(steps, axis=-1) if steps else np.zeros((*base.shape, 0))

    base = own_columns(origin, context_origin)
    gains = differences(origin, lambda start: own_columns(start, context_origin))
    context_gains = differences(context_origin, lambda context: own_columns(origin, context))
    plan = _AffinePlan(primitive, origin, base, gains, context_origin, context_gains)
    if len(_PLANS) > 256:  # libraries are loaded once per process; this bounds stale entries
        _PLANS.clear()
    _PLANS[key] = plan
    return plan


def plan_primitive(
    scene: Scene, primitive: Primitive, context: ArrayLike | None = None
) -> NDArray[np.float64]:
    """(n_updates, 9) control rows of ``primitive`` from the scene's current robot state.

    Equal (to rounding) to conditioning the ProMP (on ``context`` first, for a contextual
    primitive) on the current state at phase 0 and on the primitive's demonstrated end state
    distribution at phase 1 (:func:`conditioned_targets`) and turning its mean into control rows
    (:func:`arm_controls`, :func:`gripper_controls`; arm primitives hold the gripper command,
    hand primitives the arm at its current target), but evaluated as a precomputed affine
    function of the start state (and of the context), so planning costs microseconds instead of
    a conditioning.

    Raises:
        PrimitiveError: a context for a primitive that takes none, or of the wrong size.
    """
    state = scene.robot_state()
    plan = _affine_plan(scene, primitive, context is not None)
    own = plan.base + plan.gains @ (state[primitive.dofs] - plan.origin)
    if context is not None:
        own = own + plan.context_gains @ (primitive.checked_context(context) - plan.context_origin)
    controls = np.empty((len(own), N_CONTROLS))
    if primitive.kind == "arm":
        controls[:, :7] = own
        controls[:, 7:] = 0.5 * state[7]
    else:
        controls[:, :7] = scene.data.ctrl[:7]
        controls[:, 7] = controls[:, 8] = 0.5 * np.clip(own[:, 0], GRIPPER_CLOSED_M, GRIPPER_OPEN_M)
    return controls


def execute_primitive(
    scene: Scene, primitive: Primitive, context: ArrayLike | None = None
) -> ExecutionResult:
    """Run ``primitive`` (in ``context``) in physics from the current state, then the task hook.

    Deterministic: no randomness is involved. The caller checks ``data.warning`` / NaNs.
    """
    steps = track(scene.model, scene.data, plan_primitive(scene, primitive, context))
    scene.after_primitive(primitive.name)
    return ExecutionResult(steps)


class PrimitiveExecutor:
    """Runs the primitives of a library in a scene.

    Each primitive's ProMP is conditioned on the current robot state at phase 0 and on its
    demonstrated end state distribution at phase 1, and its mean is tracked for the ProMP's
    duration: arm primitives move the seven arm joints with the gripper command held, hand
    primitives move the gripper with the arm held at its current target.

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

    def plan(self, name: str, context: ArrayLike | None = None) -> NDArray[np.float64]:
        """(n_updates, 9) control rows of primitive ``name`` (in ``context``) from the current
        state."""
        return plan_primitive(self.scene, self.primitive(name), context)

    def execute(self, name: str, context: ArrayLike | None = None) -> int:
        """Run primitive ``name`` in physics, then the scene's ``after_primitive`` hook.

        Args:
            name: the primitive.
            context: its context (for a contextual primitive; see the module docstring).

        Returns:
            The number of physics steps taken.
        """
        return execute_primitive(self.scene, self.primitive(name), context).physics_steps
