"""A scripted demonstrator: each primitive of both tasks as an IK-planned motion run in physics.

Arm primitives are Cartesian via-points of the point between the fingers (hand pointing down),
solved by damped-least-squares IK (``envs.ik``) and joined by minimum-jerk interpolation in joint
space; hand primitives are minimum-jerk ramps of the gripper command. Every motion ends with a
short hold so that the arm settles, which makes the end state of a primitive well defined.

Natural variability, as between demonstrations by a person: via-points carry Gaussian noise
(``via_noise_m``), segment durations vary by +-``duration_jitter``, and the objects themselves
are jittered by the scene at reset. Grasp and place poses use the objects' actual positions.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError
from envs.executor import arm_controls, gripper_controls, track
from envs.ik import HAND_DOWN, DampedLeastSquaresIK
from envs.registry import load_entry_point
from envs.scenes import HAND_SITE, HOME_QPOS, Scene

#: Height of the point between the fingers above an object's base when grasping: the fingertips
#: reach 5 cm below that point, so this puts them 5 mm above the object's base.
GRASP_HEIGHT_M = {"stone": 0.055, "board": 0.055, "screw": 0.072}
#: Height above the table for transfers.
TRANSFER_HEIGHT_M = 0.16
HOLD_S = 0.25


def minimum_jerk(start: NDArray, end: NDArray, n_steps: int) -> NDArray:
    """(n_steps, ...) minimum-jerk interpolation from start (excluded) to end (included)."""
    s = np.linspace(0.0, 1.0, n_steps + 1)[1:]
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    return start + blend.reshape(-1, *([1] * np.ndim(start))) * (end - start)


def yawed_hand_down(yaw: float) -> NDArray[np.float64]:
    """(3, 3) the hand pointing down, turned by ``yaw`` (rad) about the world's vertical."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ HAND_DOWN


class ScriptedDemonstrator:
    """Demonstrates the primitives of a scene's task in physics and records them.

    Args:
        scene: a reset task scene; its ``demonstration`` names the task's scripted motions.
        rng: source of the via-point and timing noise.
        via_noise_m: standard deviation of the via-point noise (m).
        duration_jitter: relative half-width of the uniform jitter of segment durations.
    """

    def __init__(
        self,
        scene: Scene,
        rng: np.random.Generator,
        via_noise_m: float = 0.008,
        duration_jitter: float = 0.1,
    ) -> None:
        self.scene = scene
        self.rng = rng
        self.via_noise_m = via_noise_m
        self.duration_jitter = duration_jitter
        self.ik = DampedLeastSquaresIK(scene.model, HAND_SITE, scene.arm_dof_adr, HOME_QPOS)
        if not scene.demonstration:
            raise EnvError(f"{scene.task}: the scene names no scripted demonstration")
        motions = load_entry_point(scene.demonstration)
        self._motions: dict[str, Callable[[], NDArray]] = motions(scene, self)

    @property
    def primitive_names(self) -> tuple[str, ...]:
        return tuple(self._motions)

    def demonstrate(self, name: str) -> NDArray[np.float64]:
        """Run primitive ``name`` in physics from the current state.

        Returns:
            (n + 1, 8) robot states: the start state, then the state after each control update.
        """
        if name not in self._motions:
            raise EnvError(f"{self.scene.task}: no scripted primitive {name!r}")
        start = self.scene.robot_state()
        controls = self._motions[name]()
        states = np.empty((len(controls) + 1, 8))
        states[0] = start
        track(self.scene.model, self.scene.data, controls, states[1:], self.scene.arm_qpos_adr)
        self.scene.after_primitive(name)
        return states

    # Building blocks used by the scenes' ``demonstrated_motions``.

    def _n_updates(self, duration_s: float) -> int:
        jitter = self.rng.uniform(1 - self.duration_jitter, 1 + self.duration_jitter)
        return max(2, round(duration_s * jitter / self.scene.control_dt))

    def noisy(self, position: NDArray, scale: float = 1.0) -> NDArray:
        """``position`` (3,) with the demonstrator's via-point noise (``scale`` times it)."""
        return position + self.rng.normal(0.0, self.via_noise_m * scale, 3)

    _noisy = noisy

    def reach(self, via_points: list[tuple[NDArray, float]]) -> NDArray[np.float64]:
        """Control rows through Cartesian hand via-points ``[(position (3,), duration_s), ...]``.

        Raises:
            EnvError: a via-point is out of reach.
        """
        return self.reach_turned(via_points, 0.0)

    def reach_turned(
        self, via_points: list[tuple[NDArray, float]], yaw: float
    ) -> NDArray[np.float64]:
        """As :meth:`reach`, the hand pointing down turned by ``yaw`` (rad) about the vertical.

        Raises:
            EnvError: a via-point is out of reach.
        """
        orientation = HAND_DOWN if yaw == 0.0 else yawed_hand_down(yaw)
        q = self.scene.data.qpos[self.scene.arm_qpos_adr].copy()
        targets = []
        for position, duration_s in via_points:
            result = self.ik.solve(position, orientation, q)
            if not result.converged:
                raise EnvError(
                    f"{self.scene.task}: IK did not reach {np.round(position, 3)} "
                    f"(error {result.position_error_m:.4f} m)"
                )
            targets.append(minimum_jerk(q, result.qpos, self._n_updates(duration_s)))
            q = result.qpos
        return self._arm(np.concatenate(targets + [self._hold_at(q)]))

    def move_joints(self, via_points: list[tuple[NDArray, float]]) -> NDArray[np.float64]:
        """Control rows through joint-space via-points ``[(qpos (7,), duration_s), ...]``."""
        q = self.scene.data.qpos[self.scene.arm_qpos_adr].copy()
        targets = []
        for qpos, duration_s in via_points:
            targets.append(minimum_jerk(q, qpos, self._n_updates(duration_s)))
            q = qpos
        return self._arm(np.concatenate(targets + [self._hold_at(q)]))

    def home(self) -> NDArray[np.float64]:
        """Lift the hand, then return to the home posture."""
        lift = self.scene.hand_position() + np.array([0.0, 0.0, 0.1])
        up = self.ik.solve(self._noisy(lift), HAND_DOWN, self.scene.robot_state()[:7])
        home = HOME_QPOS + self.rng.normal(0.0, 0.005, 7)
        return self.move_joints([(up.qpos, 0.5), (home, 1.0)])

    def pick(self, body: str, kind: str, yaw: float = 0.0) -> NDArray[np.float64]:
        """Move the open hand from above to the grasp pose of ``body``, turned by ``yaw`` (rad)
        about the vertical from pointing down (to grasp an object turned by as much)."""
        position = self.scene.body_position(body)
        base_z = position[2] - self.scene.half_height(kind)
        above = np.array([position[0], position[1], TRANSFER_HEIGHT_M])
        grasp = np.array([position[0], position[1], base_z + GRASP_HEIGHT_M[kind]])
        grasp[:2] += self.rng.normal(0.0, 0.002, 2)
        return self.reach_turned([(self._noisy(above, 1.5), 0.9), (grasp, 0.6)], yaw)

    def place(self, target: NDArray, kind: str, surface_z: float) -> NDArray[np.float64]:
        """Carry the held object up, over ``target`` (3,), and down onto ``surface_z``."""
        start = self.scene.hand_position()
        lift = np.array([start[0], start[1], TRANSFER_HEIGHT_M])
        above = np.array([target[0], target[1], TRANSFER_HEIGHT_M])
        down = np.array([target[0], target[1], surface_z + GRASP_HEIGHT_M[kind] + 0.006])
        down[:2] += self.rng.normal(0.0, 0.002, 2)
        return self.reach([(self._noisy(lift), 0.5), (self._noisy(above, 1.5), 0.9), (down, 0.6)])

    def gripper(self, target_m: float) -> NDArray[np.float64]:
        """Ramp the gripper command to ``target_m``, then hold."""
        start = self.scene.robot_state()[7]
        ramp = minimum_jerk(np.array(start), np.array(target_m), self._n_updates(0.4))
        hold = np.full(round(HOLD_S / self.scene.control_dt), target_m)
        return gripper_controls(np.concatenate([ramp, hold]), self.scene.data.ctrl[:7].copy())

    def _arm(self, targets: NDArray) -> NDArray[np.float64]:
        scene = self.scene
        state = scene.robot_state()
        return arm_controls(state[:7], targets, state[7], scene.arm_lead_s, scene.control_dt)

    def _hold_at(self, q: NDArray) -> NDArray:
        return np.repeat(q[None], round(HOLD_S / self.scene.control_dt), axis=0)
