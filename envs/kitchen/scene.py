"""gymnasium-robotics' ``FrankaKitchen-v1``, driven through its own joint-velocity actions.

:class:`KitchenScene` owns one ``FrankaKitchen-v1`` (the registered env itself, not a copy of its
scene) and tracks joint-space reference paths with it: one reference sample per kitchen step.

The control rate is the kitchen's own: one kitchen step is ``frame_skip = 40`` physics steps of
2 ms, 80 ms per control update. Why not faster: ``frame_skip`` is a constructor argument, but
``KitchenEnv`` asserts ``round(1 / dt) == 12`` (its ``render_fps``), so only 40-43 construct; a
finer rate would mean changing the robot's ``frame_skip`` after construction, and it costs
twice: the kitchen's Python work per step (observation noise, joint lookups by name, its
reward) is paid 2-4 times as often for the same physics (``mpgrammar bench kitchen`` prints the
measured overhead per rate), and the kitchen caps a velocity action at 2 rad/s over one step, so
at 20 ms the position target may lead the joint by 0.04 rad only, less than the gravity sag of
the shoulder (0.02-0.03 rad) plus the servo lag of a moving joint.

The tracking controller. The kitchen turns a velocity action ``v`` into the position target
``q_obs + v dt`` of the arm's position servos (``q_obs``: the joint positions it observed at the
end of the last step, with its observation noise). Per update, the controller asks for the target
that makes the servo follow the reference ``r`` over the next interval: the interval's midpoint
(the target is held for the whole 80 ms), led by the servo's lag ``damping / kp`` times the
reference's velocity, plus the gravity and Coriolis torques (``qfrc_bias``) divided by ``kp``,
which the servo would otherwise sag by; it sends ``v = (target - q_obs) / dt``, clipped to the
kitchen's action range. The fingers get half the reference opening each.

The kitchen's observation. ``FrankaKitchen-v1``'s robot reads its 9 joint positions and
velocities by name every step (``robot_get_obs``: two ``mj_name2id`` lookups per joint); the
scene gives its robot :func:`indexed_robot_observation`, the same computation from addresses
looked up once (the same values and the same noise draws in the same order; tested against the
kitchen's own method), which is most of what the wrapper can cut from a primitive step's
overhead (``mpgrammar bench kitchen``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import seeding
from numpy.typing import NDArray

from envs.kitchen.logic import HOME, SUBTASKS, KitchenHand
from primitives.hand import GRIPPER_OPEN_M

if TYPE_CHECKING:
    pass

KITCHEN_ID = "FrankaKitchen-v1"
#: The kitchen's sites on the handles, which move with their doors, knobs and the kettle.
ANCHOR_SITES: dict[str, str] = {
    "microwave": "microhandle_site",
    "kettle": "kettle_site",
    "light switch": "light_site",
    "slide cabinet": "slide_site",
    "hinge cabinet": "hinge_site2",
    "top burner": "knob4_site",
    "bottom burner": "knob2_site",
}
HAND_SITE = "end_effector"
N_ARM = 7
#: The hand is at home when the point between the fingers is this close to where it is in the
#: kitchen's reset posture (the other tasks' ``HOME_RADIUS_M``).
HOME_RADIUS_M = 0.05
#: The gripper counts as open above this measured finger separation (fully open is 0.08 m;
#: closed on the kettle's handle, the thickest thing grasped, 0.066 m).
GRIPPER_OPEN_THRESHOLD_M = 0.074


def indexed_robot_observation(robot: Any) -> Any:
    """``robot._get_obs`` of ``FrankaKitchen-v1``'s robot (gymnasium-robotics 1.4's
    ``FrankaRobot._get_obs``) with the joint addresses looked up once, as a bound function.

    Same result and same generator draws as the original: the ``robot*`` joints' qpos and qvel,
    each plus ``noise_ratio * amplitude * uniform(-1, 1)`` (positions first).
    """
    model, data = robot.model, robot.data
    names = [name for name in robot.model_names.joint_names if name.startswith("robot")]
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in names]
    if any(
        model.jnt_type[i] not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
        for i in ids
    ):
        raise ValueError("the kitchen robot has a joint that is neither hinge nor slide")
    qpos_adr = np.array([model.jnt_qposadr[i] for i in ids])
    dof_adr = np.array([model.jnt_dofadr[i] for i in ids])
    n = len(ids)

    def get_obs() -> NDArray[np.float64]:
        robot_qpos = data.qpos[qpos_adr]
        robot_qvel = data.qvel[dof_adr]
        robot_qpos += (
            robot.robot_noise_ratio
            * robot.robot_pos_noise_amp[:9]
            * robot.np_random.uniform(low=-1.0, high=1.0, size=(n,))
        )
        robot_qvel += (
            robot.robot_noise_ratio
            * robot.robot_vel_noise_amp[:9]
            * robot.np_random.uniform(low=-1.0, high=1.0, size=(n,))
        )
        robot._last_robot_qpos = robot_qpos
        return np.concatenate((robot_qpos.copy(), robot_qvel.copy()))

    return get_obs


def make_kitchen(**kwargs: Any) -> Any:
    """A ``FrankaKitchen-v1`` env (unwrapped: the primitive env keeps its own time limit)."""
    import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
    return gym.make(KITCHEN_ID, **kwargs).unwrapped


class KitchenScene:
    """One ``FrankaKitchen-v1`` and the tracking controller that drives it (module docstring).

    The kitchen is built with all seven subtasks as goals, so that it reports every completion
    (``episode_task_completions``); which of them a task asks for is the env's business. It
    does not terminate when they are done (``terminate_on_tasks_completed=False``).

    Attributes:
        kitchen: the ``KitchenEnv`` (``gymnasium_robotics.envs.franka_kitchen``).
        model: its ``MjModel``; data: its ``MjData``.
        control_dt: seconds per kitchen step (control update).
        gripper_command: the commanded finger opening (m), the last reference sample's.
        home_qpos: (7,) the arm posture of the kitchen's reset, the primitives' home.
    """

    task = "kitchen"
    #: The scripted motions (``envs.kitchen.demonstration``), as for the shared ``Scene``.
    demonstration = "envs.kitchen.demonstration:scripted_motions"

    def __init__(self) -> None:
        self.kitchen = make_kitchen(
            tasks_to_complete=list(SUBTASKS), terminate_on_tasks_completed=False
        )
        self.robot = self.kitchen.robot_env
        self.robot._get_obs = indexed_robot_observation(self.robot)
        self.model: mujoco.MjModel = self.kitchen.model
        self.data: mujoco.MjData = self.kitchen.data
        self.control_dt = float(self.robot.dt)
        self.physics_steps_per_update = int(self.robot.frame_skip)
        self.hand_site = self.model.site(HAND_SITE).id
        self.arm_qpos_adr = np.arange(N_ARM)
        self.arm_dof_adr = np.arange(N_ARM)
        self.finger_qpos_adr = np.array([N_ARM, N_ARM + 1])
        gain = self.model.actuator_gainprm[: N_ARM + 2, 0]
        self._arm_gain = gain[:N_ARM].copy()
        self.arm_lead_s = self.model.dof_damping[:N_ARM] / self._arm_gain
        self._action_mid = np.asarray(self.robot.act_mid, dtype=float)
        self._action_range = np.asarray(self.robot.act_rng, dtype=float)
        self.anchor_ids = {s: self.model.site(name).id for s, name in ANCHOR_SITES.items()}
        self.home_qpos = np.asarray(self.robot.init_qpos[:N_ARM], dtype=float).copy()
        self._home_hand = self.home_hand_position()
        self.gripper_command = GRIPPER_OPEN_M
        self._observed_qpos = np.zeros(N_ARM + 2)
        self._rng_before_last_observation: dict[str, Any] | None = None
        self.last_info: dict[str, Any] = {}

    # --- state -------------------------------------------------------------------------------

    def reset(self, rng: np.random.Generator) -> None:
        """Reset the kitchen (seeded from ``rng``: its observation noise) and the gripper."""
        seed = int(rng.integers(2**31 - 1))
        obs, info = self.kitchen.reset(seed=seed)
        self._observed_qpos = obs["observation"][: N_ARM + 2].copy()
        # The reset seeds the robot's generator, then draws the observation noise from it.
        self._rng_before_last_observation = dict(seeding.np_random(seed)[0].bit_generator.state)
        self.last_info = info
        self.gripper_command = GRIPPER_OPEN_M

    def robot_state(self) -> NDArray[np.float64]:
        """(8,) arm joint positions (rad) and the commanded gripper opening (m)."""
        return np.append(self.data.qpos[:N_ARM], self.gripper_command)

    def hand_position(self) -> NDArray[np.float64]:
        """(3,) world position of the point between the fingers."""
        return self.data.site_xpos[self.hand_site].copy()

    def hand_rotation(self) -> NDArray[np.float64]:
        """(3, 3) world rotation of the hand site (columns: its axes; z points out of the hand)."""
        return self.data.site_xmat[self.hand_site].reshape(3, 3).copy()

    def gripper_opening(self) -> float:
        """The measured finger separation, m."""
        return float(self.data.qpos[self.finger_qpos_adr].sum())

    def home_hand_position(self) -> NDArray[np.float64]:
        """(3,) where the hand is in the kitchen's reset posture (kinematics on a scratch copy)."""
        home = mujoco.MjData(self.model)
        home.qpos[:] = self.robot.init_qpos
        mujoco.mj_kinematics(self.model, home)
        return home.site_xpos[self.hand_site].copy()

    def anchor_position(self, subtask: str) -> NDArray[np.float64]:
        """(3,) world position of the kitchen's site on the subtask's handle."""
        return self.data.site_xpos[self.anchor_ids[subtask]].copy()

    def hand_at_home(self) -> bool:
        """The hand is within ``HOME_RADIUS_M`` of its position in the reset posture."""
        offset = self.hand_position() - self._home_hand
        return float(np.linalg.norm(offset)) < HOME_RADIUS_M

    def gripper_open(self) -> bool:
        """The measured finger separation is above ``GRIPPER_OPEN_THRESHOLD_M``."""
        return self.gripper_opening() > GRIPPER_OPEN_THRESHOLD_M

    def hand(self) -> KitchenHand:
        """The hand's place (home, else the subtask of the nearest handle site) and gripper."""
        place = HOME
        if not self.hand_at_home():
            hand = self.hand_position()
            place = min(
                SUBTASKS, key=lambda s: float(np.linalg.norm(hand - self.anchor_position(s)))
            )
        return KitchenHand(place, not self.gripper_open())

    def completed(self) -> tuple[str, ...]:
        """The subtasks the kitchen has counted as completed this episode, in order."""
        return tuple(self.kitchen.episode_task_completions)

    # --- control -----------------------------------------------------------------------------

    def track(
        self, reference: NDArray[np.float64], states: NDArray[np.float64] | None = None
    ) -> int:
        """Follow a reference path, one kitchen step per sample after the first.

        Args:
            reference: (n + 1, 8) robot states (``robot_state`` layout) at the control
                instants; the first is where the path starts (the current state).
            states: optional (n, 8) output: the robot state after each kitchen step (measured
                arm joints, commanded gripper opening).

        Returns:
            The number of physics steps taken.
        """
        data, kitchen = self.data, self.kitchen
        dt = self.control_dt
        lead = self.arm_lead_s / dt
        last = len(reference) - 2
        # The reference's part of every target, for all updates at once: the interval's
        # midpoint led by the servo lag (arm), half the opening per finger.
        now, nxt = reference[:-1, :N_ARM], reference[1:, :N_ARM]
        planned = np.empty((len(reference) - 1, N_ARM + 2))
        planned[:, :N_ARM] = 0.5 * (now + nxt) + lead * (nxt - now)
        planned[:, N_ARM:] = 0.5 * reference[1:, N_ARM : N_ARM + 1]
        desired = np.empty(N_ARM + 2)
        velocity = np.empty(N_ARM + 2)
        for i in range(len(reference) - 1):
            desired[:] = planned[i]
            desired[:N_ARM] += data.qfrc_bias[:N_ARM] / self._arm_gain
            np.subtract(desired, self._observed_qpos, out=velocity)
            velocity /= dt
            action = np.clip((velocity - self._action_mid) / self._action_range, -1.0, 1.0)
            if i == last:
                self._rng_before_last_observation = dict(self.robot.np_random.bit_generator.state)
            obs, _, _, _, self.last_info = kitchen.step(action)
            self._observed_qpos = obs["observation"][: N_ARM + 2]
            if states is not None:
                states[i, :N_ARM] = data.qpos[:N_ARM]
                states[i, N_ARM] = reference[i + 1, N_ARM]
        if len(reference) > 1:
            self.gripper_command = float(reference[-1, N_ARM])
        return (len(reference) - 1) * self.physics_steps_per_update

    # --- pickling support (``PrimitiveEnv`` saves the physics state itself) -------------------

    @property
    def kitchen_state(self) -> dict[str, Any]:
        """The kitchen's Python-side state: completions, its generator, what the next step reads."""
        return {
            "episode_task_completions": list(self.kitchen.episode_task_completions),
            "tasks_to_complete": sorted(self.kitchen.tasks_to_complete),
            "robot_rng": self.robot.np_random.bit_generator.state,
            "robot_rng_before_last_observation": self._rng_before_last_observation,
            # Read by the controller before the next step's physics recomputes it; after a
            # restore, mj_forward would give its value at the state, not the step's.
            "arm_bias": self.data.qfrc_bias[:N_ARM].copy(),
            "gripper_command": self.gripper_command,
            "last_info": dict(self.last_info),
        }

    @kitchen_state.setter
    def kitchen_state(self, state: dict[str, Any]) -> None:
        """Restore :attr:`kitchen_state` after the physics state has been restored.

        The kitchen's next velocity action is relative to the noisy joint observation it made at
        the end of its last step. To have it again, the robot's public ``reset_model`` re-observes
        the restored state with the robot's generator rewound to where it was before that
        observation's noise was drawn; the generator is then set to where it was after the step.
        """
        kitchen, robot = self.kitchen, self.robot
        kitchen.episode_task_completions[:] = state["episode_task_completions"]
        kitchen.tasks_to_complete = set(state["tasks_to_complete"])
        self.gripper_command = float(state["gripper_command"])
        self.last_info = dict(state["last_info"])
        before = state["robot_rng_before_last_observation"]
        if before is not None:
            physics = _get_state(self.model, self.data)
            init_qpos, init_qvel = robot.init_qpos, robot.init_qvel
            robot.init_qpos, robot.init_qvel = self.data.qpos.copy(), self.data.qvel.copy()
            robot.np_random.bit_generator.state = before
            try:
                observed = robot.reset_model()
            finally:
                robot.init_qpos, robot.init_qvel = init_qpos, init_qvel
            _set_state(self.model, self.data, physics)
            self._observed_qpos = np.asarray(observed[: N_ARM + 2], dtype=float).copy()
        self._rng_before_last_observation = before
        robot.np_random.bit_generator.state = state["robot_rng"]
        self.data.qfrc_bias[:N_ARM] = state["arm_bias"]


_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _get_state(model: mujoco.MjModel, data: mujoco.MjData) -> NDArray[np.float64]:
    state = np.empty(mujoco.mj_stateSize(model, _STATE))
    mujoco.mj_getState(model, data, state, _STATE)
    return state


def _set_state(model: mujoco.MjModel, data: mujoco.MjData, state: NDArray[np.float64]) -> None:
    mujoco.mj_setState(model, data, state, _STATE)
    mujoco.mj_forward(model, data)
