"""The scripted kitchen demonstrator: each primitive as an IK-planned reference run in physics.

Arm primitives are poses of the point between the fingers (the kitchen's ``end_effector`` site),
solved by the project's damped-least-squares IK (``envs.ik``) on the kitchen's own model:
joint-space minimum-jerk moves between solved poses for the free-space parts (reach, retreat),
and an IK solve per control update along a Cartesian path for the parts in contact (approach,
pull, push, turn, carry). The doors, knobs and switch are followed through their own kinematics
(their joint moved on a scratch ``MjData``): the hand keeps its offset to the handle's site while
the joint sweeps, and for a knob it turns with it. Grasps of vertical bars (microwave, hinge
door) keep the hand's orientation and let the bar turn in the fingers, which keeps the arm far
from its joint limits. The gripper is symmetric, so of each grasp orientation and the one turned
by pi about the approach axis, and of the approach tilts, ``GRASPS`` holds the one farthest from
the joint limits.

Every path is timed so that no joint exceeds ``MAX_JOINT_SPEED`` (the kitchen's velocity actions
saturate at 2 rad/s, and the servo's lag needs part of that range), and every motion ends with a
short hold so that its end state is well defined.

Natural variability, as between demonstrations by a person: poses carry Gaussian noise
(``via_noise_m``), durations vary by +-``duration_jitter``, the end angles of doors and knobs
vary a little, and the order of the subtasks and the state the previous ones left differ.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.demonstrator import ScriptedDemonstrator, minimum_jerk
from envs.errors import EnvError
from envs.ik import DampedLeastSquaresIK
from envs.kitchen.logic import SHORT_NAMES, SUBTASKS, VERBS, subtask_primitives
from envs.kitchen.scene import HAND_SITE, N_ARM, KitchenScene
from primitives.hand import GRIPPER_CLOSED_M, GRIPPER_OPEN_M

#: Peak joint speed of planned motions, rad/s.
MAX_JOINT_SPEED = 0.8
HOLD_S = 0.24
GRIPPER_RAMP_S = 0.5
#: Distance of the pre-grasp pose from the grasp, along the approach, m.
PRE_GRASP_M = 0.12
#: Site frame of a hand pointing at the kitchen (+y): site x = world z, y = world x, z = world y.
HAND_FORWARD = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
#: The same grasp turned by pi about the approach axis (the gripper is symmetric).
FLIP = np.diag([-1.0, -1.0, 1.0])
#: The microwave stands turned by 0.3 rad about z (its body's ``euler`` in the kitchen XML).
MICROWAVE_YAW_RAD = 0.3
#: Kettle body position on the top left burner (the kitchen's goal is (-0.23, 0.75, 1.62); a
#: little short of it keeps the arm out of its reach limit).
KETTLE_TARGET = np.array([-0.23, 0.72, 1.62])
KETTLE_LIFT_M = 0.06
#: End angles of the articulated subtasks (the kitchen's goals: microwave -0.75, hinge door
#: 1.45, knobs -0.88 and -0.92; within its 0.3 threshold, these leave margin).
MICROWAVE_OPEN_RAD = -0.8
HINGE_OPEN_RAD = 1.4
KNOB_TURN_RAD = -0.95
#: Where the closed fingertips start pushing (the middle of the finger pads, 3.5 cm beyond the
#: hand site): right of the light switch's lever tip; left of the slide door's handle, 4 cm
#: above its middle (both relative to the handles' sites).
LIGHT_CONTACT_OFFSET = np.array([0.051, -0.013, 0.0])
LIGHT_PUSH_M = np.array([-0.12, 0.0, 0.0])
SLIDE_CONTACT_OFFSET = np.array([-0.034, 0.0, 0.04])
PAD_MIDDLE_M = 0.035
#: After a push the hand backs off this far along the approach, so that the fingers are clear
#: of the lever or handle and can open (pressed against it, they could not).
PUSH_BACK_OFF_M = 0.06
#: The fingertips reach 5 cm beyond the hand site.
FINGERTIP_M = 0.05
SLIDE_PUSH_M = np.array([0.32, 0.0, 0.0])


def rotation_z(angle: float) -> NDArray[np.float64]:
    """(3, 3) rotation about world z."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def tilted(rotation: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """``rotation`` turned about its own y axis (the fingers' closing axis) by ``angle``.

    For a hand pointing at the kitchen, a negative angle points the approach downwards.
    """
    c, s = np.cos(angle), np.sin(angle)
    return rotation @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def tilted_down(angle: float) -> NDArray[np.float64]:
    """Site frame approaching along (0, sin a, -cos a), fingers closing across world x."""
    s, c = np.sin(angle), np.cos(angle)
    return np.column_stack([(-1.0, 0.0, 0.0), (0.0, c, s), (0.0, s, -c)])


@dataclass(frozen=True)
class GraspSpec:
    """How the hand meets a subtask's handle.

    Attributes:
        rotation: (3, 3) site frame at the handle (columns: site axes in world coordinates).
        offset: (3,) from the handle's site to the point of the fingers that meets it, world
            frame, m.
        depth_m: how far beyond the hand site, along the approach, that point of the fingers
            is: 0 for bars grasped between the fingers' middles, the pads' middle for pushes,
            the fingertips for the knobs (whose bars stand only 3.6 cm off their plates).
    """

    rotation: NDArray[np.float64]
    offset: NDArray[np.float64]
    depth_m: float = 0.0


#: Per subtask, chosen by the largest margin to the joint limits over the reach and the
#: motion (an IK sweep over approach tilts, grasp heights along the bar and the two
#: symmetric grasps): the bars are grasped off centre and the approaches tilted down, which
#: keeps the arm away from its singular, fully stretched posture (the smallest margin per
#: subtask was 0-0.47 rad with level grasps at the bars' centres, and is 0.12-1.1 rad so).
GRASPS: dict[str, GraspSpec] = {
    "microwave": GraspSpec(
        tilted(rotation_z(MICROWAVE_YAW_RAD) @ HAND_FORWARD, -0.5), np.array([0.0, 0.0, 0.06])
    ),
    "kettle": GraspSpec(tilted_down(0.5) @ FLIP, np.zeros(3)),
    "light switch": GraspSpec(tilted(HAND_FORWARD, -0.3), LIGHT_CONTACT_OFFSET, PAD_MIDDLE_M),
    "slide cabinet": GraspSpec(tilted(HAND_FORWARD, -0.3), SLIDE_CONTACT_OFFSET, PAD_MIDDLE_M),
    "hinge cabinet": GraspSpec(tilted(HAND_FORWARD, -0.1), np.array([0.0, 0.0, -0.08])),
    # Fingertips 1.7 cm (top) and 0.7 cm (bottom) off the knob's plate, the pads across the
    # bar's middle (measured: 16/16 and 24/24 turns; nearer, the open fingers touched the plate
    # of the top knob, farther, 19/24 of the bottom knob turned).
    "top burner": GraspSpec(tilted(HAND_FORWARD, -0.9), np.array([0.0, 0.0, -0.02]), FINGERTIP_M),
    # From below: from above, the hand would pass the top burner's knob 1.8 cm over this one.
    "bottom burner": GraspSpec(
        tilted(HAND_FORWARD, 0.7) @ FLIP, np.array([0.0, 0.01, 0.012]), FINGERTIP_M
    ),
}
PUSHED = ("light switch", "slide cabinet")
#: Kitchen joints moved by the articulated subtasks.
JOINTS = {
    "microwave": "microwave",
    "hinge cabinet": "right_hinge_cabinet",
    "top burner": "knob_Joint_4",
    "bottom burner": "knob_Joint_2",
}


Pose = tuple[NDArray[np.float64], NDArray[np.float64]]


class ObjectKinematics:
    """Site poses of the kitchen with one joint moved, on a scratch ``MjData``."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self._data = mujoco.MjData(model)

    def site_pose(self, qpos: NDArray[np.float64], site: str, joint: str, value: float) -> Pose:
        """(position (3,), rotation (3, 3)) of ``site`` at ``qpos`` with ``joint`` at ``value``."""
        data = self._data
        data.qpos[:] = qpos
        data.qpos[self._model.joint(joint).qposadr[0]] = value
        mujoco.mj_kinematics(self._model, data)
        index = self._model.site(site).id
        return data.site_xpos[index].copy(), data.site_xmat[index].reshape(3, 3).copy()


@dataclass
class _Grasp:
    """What a subtask's reach chose, for its later primitives."""

    rotation: NDArray[np.float64]
    approach: NDArray[np.float64]


class KitchenDemonstrator(ScriptedDemonstrator):
    """Demonstrates the kitchen primitives in physics and records them.

    The shared ``ScriptedDemonstrator`` with the kitchen's motions (:func:`scripted_motions`),
    which return reference paths for the kitchen's tracking controller
    rather than actuator targets.

    Args:
        scene: a reset :class:`KitchenScene`.
        rng: source of the pose and timing noise.
        via_noise_m: standard deviation of the pose noise, m.
        duration_jitter: relative half-width of the uniform jitter of durations.
    """

    scene: KitchenScene  # type: ignore[assignment]  # the kitchen duck-types the shared Scene

    def __init__(
        self,
        scene: KitchenScene,
        rng: np.random.Generator,
        via_noise_m: float = 0.004,
        duration_jitter: float = 0.1,
    ) -> None:
        super().__init__(scene, rng, via_noise_m, duration_jitter)  # type: ignore[arg-type]
        model = scene.model
        self.ik = DampedLeastSquaresIK(model, HAND_SITE, scene.arm_dof_adr, scene.home_qpos)
        self.kinematics = ObjectKinematics(model)
        self._lower = model.jnt_range[:N_ARM, 0]
        self._upper = model.jnt_range[:N_ARM, 1]
        self._grasps: dict[str, _Grasp] = {}

    def demonstrate(self, name: str) -> NDArray[np.float64]:
        """Run primitive ``name`` in physics from the current state.

        Returns:
            (n + 1, 8) robot states: the start state, then the state after each kitchen step.

        Raises:
            EnvError: unknown primitive, or a pose out of the arm's reach.
        """
        if name not in self._motions:
            raise EnvError(f"kitchen: no scripted primitive {name!r}")
        reference = self._motions[name]()
        states = np.empty((len(reference), 8))
        states[0] = reference[0]
        self.scene.track(reference, states[1:])
        return states

    # --- the subtasks ------------------------------------------------------------------------

    def reach_handle(self, subtask: str) -> NDArray[np.float64]:
        """From home to the subtask's handle: a joint move to the pre-grasp pose, then in.

        For the pushed handles (light switch, slide door) the reach ends at the pre-grasp pose,
        so that the fingers close in free space.
        """
        scene = self.scene
        spec = GRASPS[subtask]
        rotation, approach = spec.rotation, spec.rotation[:, 2]
        start = self._start_pose(subtask)
        pre = self._noisy(start - PRE_GRASP_M * approach, 2.0)
        pre_qpos = self._solve(pre, rotation)
        self._grasps[subtask] = _Grasp(rotation, approach)
        path = self._joint_path(scene.robot_state()[:N_ARM], pre_qpos)
        if subtask not in PUSHED:
            grasp = start + self._lateral_noise(approach)
            path = self._join(path, self._line(path[-1], pre, grasp, rotation))
        return self._reference(path)

    def _start_pose(self, subtask: str) -> NDArray[np.float64]:
        """(3,) where the hand site meets the handle (grasps) or starts pushing (pushes)."""
        spec = GRASPS[subtask]
        point = self.scene.anchor_position(subtask) + spec.offset
        return point - spec.depth_m * spec.rotation[:, 2]

    def operate(self, subtask: str) -> NDArray[np.float64]:
        """The motion that does the subtask, from the hand at its handle."""
        scene = self.scene
        grasp = self._grasps.get(subtask)
        if grasp is None:
            raise EnvError(f"kitchen: {VERBS[subtask]} needs reach_{SHORT_NAMES[subtask]} first")
        rotation = grasp.rotation
        q = scene.robot_state()[:N_ARM]
        hand = scene.hand_position()
        if subtask in PUSHED:
            push = LIGHT_PUSH_M if subtask == "light switch" else SLIDE_PUSH_M
            start = self._start_pose(subtask) + self._lateral_noise(grasp.approach)
            end = start + push * self.rng.uniform(0.95, 1.05)
            back = end - PUSH_BACK_OFF_M * grasp.approach
            path = self._line(q, hand, start, rotation)
            path = self._join(path, self._line(path[-1], start, end, rotation))
            return self._reference(self._join(path, self._line(path[-1], end, back, rotation)))
        if subtask == "kettle":
            return self._reference(self._carry(q, hand, rotation))
        joint = JOINTS[subtask]
        site = scene.model.site(scene.anchor_ids[subtask]).name
        qpos = scene.data.qpos.copy()
        angle0 = float(scene.data.qpos[scene.model.joint(joint).qposadr[0]])
        target = {"microwave": MICROWAVE_OPEN_RAD, "hinge cabinet": HINGE_OPEN_RAD}
        end_angle = target.get(subtask, KNOB_TURN_RAD) + float(self.rng.normal(0.0, 0.02))
        site0, site_rot0 = self.kinematics.site_pose(qpos, site, joint, angle0)
        offset = site_rot0.T @ (hand - site0)
        turns_with_joint = subtask.endswith("burner")

        def pose(s: float) -> Pose:
            position, site_rot = self.kinematics.site_pose(
                qpos, site, joint, angle0 + s * (end_angle - angle0)
            )
            if turns_with_joint:
                return position + site_rot @ offset, site_rot @ site_rot0.T @ rotation
            return position + site_rot0 @ offset, rotation

        return self._reference(self._cartesian(q, pose))

    def retreat(self, subtask: str) -> NDArray[np.float64]:
        """Back off along the hand's axis, then a joint move home."""
        scene = self.scene
        q = scene.robot_state()[:N_ARM]
        hand, rotation = scene.hand_position(), scene.hand_rotation()
        back = hand - PRE_GRASP_M * rotation[:, 2] + np.array([0.0, 0.0, 0.02])
        path = self._line(q, hand, back, rotation)
        home = self.scene.home_qpos + self.rng.normal(0.0, 0.004, N_ARM)
        self._grasps.pop(subtask, None)
        return self._reference(self._join(path, self._joint_path(path[-1], home)))

    def _carry(
        self, q: NDArray[np.float64], hand: NDArray[np.float64], rotation: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Lift the kettle, carry it over the top left burner, set it down."""
        adr = self.scene.model.joint("kettle").qposadr[0]
        kettle = self.scene.data.qpos[adr : adr + 3]
        target = KETTLE_TARGET + (hand - kettle) + self._lateral_noise(np.array([0.0, 0.0, 1.0]))
        lift = np.array([0.0, 0.0, KETTLE_LIFT_M])
        waypoints = [hand, hand + lift, target + lift, target + np.array([0.0, 0.0, 0.005])]
        path = q[None]
        for start, end in zip(waypoints[:-1], waypoints[1:], strict=True):
            path = self._join(path, self._line(path[-1], start, end, rotation))
        return path

    # --- building blocks ---------------------------------------------------------------------

    def gripper_ramp(self, target_m: float) -> NDArray[np.float64]:
        """Reference ramping the gripper command to ``target_m`` with the arm held, then hold."""
        state = self.scene.robot_state()
        n = self._n_updates(GRIPPER_RAMP_S)
        ramp = minimum_jerk(np.array(state[N_ARM]), np.array(target_m), n)
        openings = np.concatenate([[state[N_ARM]], ramp, np.full(self._n_hold(), target_m)])
        reference = np.repeat(state[None], len(openings), axis=0)
        reference[:, N_ARM] = openings
        return reference

    def _reference(self, arm_path: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n + 1, 8) reference from an arm path, the gripper command held, then a hold."""
        path = np.vstack([arm_path, np.repeat(arm_path[-1:], self._n_hold(), axis=0)])
        reference = np.empty((len(path), 8))
        reference[:, :N_ARM] = path
        reference[:, N_ARM] = self.scene.gripper_command
        reference[0, :N_ARM] = self.scene.robot_state()[:N_ARM]
        return reference

    def _solve(self, position: NDArray[np.float64], rotation: NDArray[np.float64]) -> NDArray:
        """(7,) joint positions putting the hand at the pose, from the current posture.

        Raises:
            EnvError: the IK does not converge.
        """
        q = self.scene.robot_state()[:N_ARM]
        result = self.ik.solve(position, rotation, q, max_iterations=300, rest_gain=0.0)
        if not result.converged:
            raise EnvError(
                f"kitchen: IK did not reach {np.round(position, 3)} "
                f"(error {result.position_error_m:.4f} m)"
            )
        return result.qpos

    def _joint_path(self, start: NDArray[np.float64], end: NDArray[np.float64]) -> NDArray:
        """(n + 1, 7) minimum-jerk joint path, timed by the peak joint speed."""
        duration = 1.875 * float(np.max(np.abs(end - start))) / MAX_JOINT_SPEED
        return np.vstack([start, minimum_jerk(start, end, self._n_updates(max(duration, 0.5)))])

    def _line(
        self,
        q: NDArray[np.float64],
        start: NDArray[np.float64],
        end: NDArray[np.float64],
        rotation: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """(n + 1, 7) joint path moving the hand on a straight line at a fixed rotation."""
        return self._cartesian(q, lambda s: (start + s * (end - start), rotation))

    def _cartesian(self, q: NDArray[np.float64], pose: Callable[[float], Pose]) -> NDArray:
        """(n + 1, 7) joint path through ``pose(s)``, s in [0, 1], minimum-jerk in time.

        The path is solved twice: densely to measure the joints' travel, which sets the
        duration, then once per control update.

        Raises:
            EnvError: a pose out of reach.
        """
        dense = self._solve_path(q, pose, np.linspace(0.0, 1.0, 41)[1:])
        travel = np.max(np.sum(np.abs(np.diff(np.vstack([q, dense]), axis=0)), axis=0))
        n = self._n_updates(max(1.875 * float(travel) / MAX_JOINT_SPEED, 0.5))
        phases = minimum_jerk(np.array(0.0), np.array(1.0), n)
        return np.vstack([q, self._solve_path(q, pose, phases)])

    def _solve_path(
        self, q: NDArray[np.float64], pose: Callable[[float], Pose], phases: NDArray
    ) -> NDArray[np.float64]:
        out = np.empty((len(phases), N_ARM))
        for i, phase in enumerate(phases):
            position, rotation = pose(float(phase))
            result = self.ik.solve(position, rotation, q, max_iterations=100, rest_gain=0.0)
            if result.position_error_m > 0.005:
                raise EnvError(
                    f"kitchen: IK did not reach {np.round(position, 3)} "
                    f"(error {result.position_error_m:.4f} m)"
                )
            q = out[i] = result.qpos
        return out

    @staticmethod
    def _join(first: NDArray[np.float64], second: NDArray[np.float64]) -> NDArray[np.float64]:
        """Two paths one after the other (the second starts where the first ends)."""
        return np.vstack([first, second[1:]])

    def _n_hold(self) -> int:
        return max(1, round(HOLD_S / self.scene.control_dt))

    def _lateral_noise(self, axis: NDArray[np.float64]) -> NDArray[np.float64]:
        """Noise of ``via_noise_m / 2`` perpendicular to ``axis`` (not along the approach)."""
        noise = self.rng.normal(0.0, 0.5 * self.via_noise_m, 3)
        unit = axis / np.linalg.norm(axis)
        return noise - unit * (noise @ unit)


def scripted_motions(
    scene: KitchenScene, demonstrator: KitchenDemonstrator
) -> dict[str, Callable[[], NDArray[np.float64]]]:
    """The scripted motion of every primitive (``envs.demonstrator.ScriptedDemonstrator``)."""
    motions: dict[str, Callable[[], NDArray[np.float64]]] = {
        "close": lambda: demonstrator.gripper_ramp(GRIPPER_CLOSED_M),
        "open": lambda: demonstrator.gripper_ramp(GRIPPER_OPEN_M),
    }
    for subtask in SUBTASKS:
        reach, _, verb, _, retreat = subtask_primitives(subtask)
        for name, motion in (
            (reach, demonstrator.reach_handle),
            (verb, demonstrator.operate),
            (retreat, demonstrator.retreat),
        ):
            motions[name] = functools.partial(motion, subtask)
    return motions
