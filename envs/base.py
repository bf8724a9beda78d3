"""The shared base of the primitive-level tasks: one Gymnasium step executes one primitive.

Like Gymnasium's ``MujocoEnv``, :class:`PrimitiveEnv` owns the physics (a scene of
``envs/scenes.py``) and the step/reset/render machinery; a task subclass fills in the hooks
``_get_obs``, ``_reward`` (named reward terms, summed into the step's reward and reported in
``info["reward_terms"]``; it also sets the step's ``envs.logic.Outcome``, from which the base
answers ``_is_success``, ``_is_terminated`` and ``_reason``) and ``_feasible``.

The primitive library comes from a file shipped as package data (``envs/<task>/data/library.npz``,
learned from the scripted demonstrations of issue 4); it is loaded once per process
(:func:`load_task_library`), so ``gym.make`` and vector-env workers start in well under a second.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.contexts import primitive_context
from envs.episode import PrimitiveEpisode
from envs.errors import EnvError
from envs.executor import execute_primitive
from envs.layout import ObservationLayout
from envs.logic import Outcome
from envs.registry import get_task, make_scene
from primitives.hand import GRIPPER_OPEN_M
from primitives.library import PrimitiveLibrary

#: The arm is "at home" when the point between the fingers is this close to where it is in the
#: home keyframe (a hand pose: the redundant joints may differ).
HOME_RADIUS_M = 0.05
#: With ``PrimitiveEnv.closed_from_fingers``, fingers measured below this fraction of fully open
#: are closed: an open hand settles at the full opening, a hand closed on a 4 cm stone at half.
MEASURED_OPEN_FRACTION = 0.9


@cache
def load_task_library(path: str) -> PrimitiveLibrary:
    """The primitive library in ``path``, loaded once per process (module-level cache).

    Raises:
        EnvError: the file is missing or not a primitive library.
    """
    if not Path(path).is_file():
        raise EnvError(f"{path}: primitive library file not found")
    return PrimitiveLibrary.load(path)


class PrimitiveEnv(PrimitiveEpisode):
    """Base class of the primitive-level tasks (see the task classes for the full docs); the
    episode bookkeeping is ``envs.episode.PrimitiveEpisode``'s, shared with the twins.

    Args:
        render_mode: ``None`` or ``"rgb_array"`` (MuJoCo's offscreen renderer).
        max_primitives: primitives after which the episode is truncated (task default if None).
        library_path: primitive library file (default: the task's shipped library).
        width: rendered image width, pixels.
        height: rendered image height, pixels.
        camera: name of the scene camera used by ``render``, or ``"closeup"`` for a free
            camera nearer to the task's objects.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012
    #: Python-side task bookkeeping that a pickled env carries (the physics state is separate).
    task_state_attributes: ClassVar[tuple[str, ...]] = ()
    #: Likewise for attributes of the scene (e.g. the toolbox's handed-over items).
    scene_state_attributes: ClassVar[tuple[str, ...]] = ()
    #: Point (m, world) that the free ``camera="closeup"`` of ``render`` looks at.
    closeup_lookat: ClassVar[tuple[float, float, float]] = (0.5, 0.0, 0.2)
    #: Its distance (m), azimuth and elevation (degrees).
    closeup_view: ClassVar[tuple[float, float, float]] = (1.5, 120.0, -30.0)
    #: Read "gripper closed" from the measured finger opening (below
    #: ``MEASURED_OPEN_FRACTION`` of fully open) instead of from the command (the v0 tasks).
    closed_from_fingers: ClassVar[bool] = False
    #: MjModel arrays a scene changes while it runs (the toolbox takes items out of play).
    mutable_model_fields: ClassVar[tuple[str, ...]] = (
        "geom_contype",
        "geom_conaffinity",
        "body_gravcomp",
    )

    def __init__(
        self,
        render_mode: str | None = None,
        max_primitives: int | None = None,
        library_path: str | None = None,
        width: int = 320,
        height: int = 240,
        camera: str = "overview",
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvError(f"{type(self).__name__}: unsupported render_mode {render_mode!r}")
        self._init_kwargs = {
            "render_mode": render_mode,
            "max_primitives": max_primitives,
            "library_path": library_path,
            "width": width,
            "height": height,
            "camera": camera,
        }
        name = type(self).__name__
        self.max_primitives = self._max_primitives(max_primitives)
        for label, size in (("width", width), ("height", height)):
            if not isinstance(size, int | np.integer) or size < 1:
                raise EnvError(f"{name}: {label} must be a positive integer (pixels), got {size!r}")
        self.render_mode = render_mode
        path = library_path or str(get_task(self.task).library_path)
        self.library = load_task_library(path)
        missing = [name for name in self.primitive_order if name not in self.library]
        if missing:
            raise EnvError(f"{path}: library lacks the {self.task} primitives {missing}")
        self.primitive_names: tuple[str, ...] = self.primitive_order
        self._primitives = [self.library[name] for name in self.primitive_names]
        self.scene = self._make_scene()
        self.model, self.data = self.scene.model, self.scene.data
        self._home_hand = self._home_hand_position()
        self.layout = self._observation_layout()
        self.action_space = gym.spaces.Discrete(len(self.primitive_names))
        self.observation_space = self.layout.space()
        cameras = [self.model.camera(i).name for i in range(self.model.ncam)]
        if camera != "closeup" and camera not in cameras:
            raise EnvError(
                f"{type(self).__name__}: unknown camera {camera!r} (choose from "
                f"{', '.join([*cameras, 'closeup'])})"
            )
        self._width, self._height, self._camera = width, height, camera
        self._renderer: mujoco.Renderer | None = None
        self._start_episode()
        self._warnings = np.zeros(len(self.data.warning), dtype=np.int64)
        self._init_task()

    # --- hooks of a task ---------------------------------------------------------------------

    def _make_scene(self) -> Any:
        """The task's scene object (``envs/scenes.py``)."""
        return make_scene(self.task)

    def _observation_layout(self) -> ObservationLayout:
        raise NotImplementedError

    def _home_hand_position(self) -> NDArray[np.float64]:
        """(3,) world position of the hand site at home (default: the ``home`` keyframe)."""
        home = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, home, self.model.key("home").id)
        mujoco.mj_kinematics(self.model, home)
        return home.site_xpos[self.scene.hand_site].copy()

    def _init_task(self) -> None:
        """Look up the task's model addresses once, at construction."""

    def _reset_task(self) -> None:
        """Reset the task's symbolic bookkeeping after the scene was reset."""

    def _get_obs(self) -> NDArray[np.float64]:
        raise NotImplementedError

    def _reward(self) -> Mapping[str, float]:
        """Named reward terms of the primitive just executed; sets ``self._outcome``."""
        raise NotImplementedError

    # The task's verdict on the step, from the outcome ``_reward`` set (``envs.logic``).
    _outcome: Outcome

    def _is_success(self) -> bool:
        return self._outcome.success

    def _is_terminated(self) -> bool:
        return self._outcome.terminated

    def _reason(self) -> str:
        """Why the episode terminated ("" while it goes on)."""
        return self._outcome.reason

    def _feasible(self) -> NDArray[np.bool_]:
        """(n_actions,) physically feasible primitives in the current state."""
        raise NotImplementedError

    # --- Gymnasium API -----------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        super().reset(seed=seed)
        self.scene.reset(self.np_random)
        self._start_episode()
        self._warnings[:] = [w.number for w in self.data.warning]
        self._reset_task()
        return self._observation(), self._reset_info()

    def step(
        self, action: int | np.integer
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        action, name, feasible = self._choose(action)
        physics_steps, sim_error = 0, ""
        if feasible:
            physics_steps, sim_error = self._execute(action)
        self._count(action)
        if sim_error:
            # Unstable physics: the state is meaningless, so neither reward nor success.
            info: dict[str, Any] = {
                "primitive": name,
                "feasible": feasible,
                "physics_steps": physics_steps,
                "sim_error": sim_error,
                "reward_terms": {},
                "is_success": False,
                "reason": "sim_error",
                "action_mask": self.action_masks(),
            }
            return self._observation(), 0.0, False, True, info
        terms = dict(self._reward())
        outcome = Outcome(terms, self._is_terminated(), self._is_success(), self._reason())
        reward, terminated, truncated, info = self._conclude(name, feasible, physics_steps, outcome)
        return self._observation(), reward, terminated, truncated, info

    def _observation(self) -> NDArray[np.float64]:
        """The task's observation, made finite and clipped into the observation space."""
        obs = np.nan_to_num(self._get_obs(), nan=0.0, posinf=0.0, neginf=0.0)
        return np.clip(obs, self.layout.low, self.layout.high, out=obs)

    def render(self) -> NDArray[np.uint8] | None:
        """(height, width, 3) RGB image from the scene camera, or None without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self._height, self._width)
        camera: str | mujoco.MjvCamera = self._camera
        if camera == "closeup":
            camera = mujoco.MjvCamera()
            camera.lookat[:] = self.closeup_lookat
            camera.distance, camera.azimuth, camera.elevation = self.closeup_view
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- physics -----------------------------------------------------------------------------

    def _execute(self, action: int) -> tuple[int, str]:
        """Run primitive ``action`` in physics; returns (physics steps, sim error or "").

        A contextual primitive (a library learned with contexts, ``envs.contexts``) runs in the
        context observed in the scene now; the shipped v0 libraries have none.
        """
        primitive = self._primitives[action]
        context = primitive_context(self.scene, primitive)
        result = execute_primitive(self.scene, primitive, context)
        return int(result.physics_steps), self._sim_error()

    def _sim_error(self) -> str:
        """A description of a physics instability since reset, or "" when the state is sane."""
        numbers = np.fromiter((w.number for w in self.data.warning), dtype=np.int64)
        new = np.flatnonzero(numbers > self._warnings)
        if new.size:
            names = [mujoco.mjtWarning(int(i)).name for i in new]
            self._warnings[:] = numbers
            return "MuJoCo warning " + ", ".join(names)
        if not (np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()):
            return "non-finite qpos/qvel"
        return ""

    # --- shared observation parts ------------------------------------------------------------

    def _robot_obs(self, out: NDArray[np.float64]) -> None:
        """Fill the arm and gripper entries shared by every task, and the episode's
        (``previous_primitive``, ``progress``)."""
        scene, lay = self.scene, self.layout
        out[lay["arm_qpos"]] = self.data.qpos[scene.arm_qpos_adr]
        out[lay["arm_qvel"]] = self.data.qvel[scene.arm_dof_adr]
        out[lay["gripper_opening"]] = self.data.qpos[self.scene.finger_qpos_adr].sum()
        out[lay["gripper_command"]] = self.data.ctrl[7] + self.data.ctrl[8]
        self._episode_obs(out)

    def _gripper_closed(self) -> bool:
        """The gripper is closed: with ``closed_from_fingers``, the measured finger opening is
        below ``MEASURED_OPEN_FRACTION`` of fully open (closed on nothing, or on an object);
        otherwise the command is below half open (the last hand primitive closed it)."""
        if self.closed_from_fingers:
            opening = self.data.qpos[self.scene.finger_qpos_adr].sum()
            return bool(opening < MEASURED_OPEN_FRACTION * GRIPPER_OPEN_M)
        return bool(self.data.ctrl[7] + self.data.ctrl[8] < 0.5 * GRIPPER_OPEN_M)

    def _at_home(self) -> bool:
        """The hand is within ``HOME_RADIUS_M`` of its home position."""
        offset = self.data.site_xpos[self.scene.hand_site] - self._home_hand
        return bool(np.linalg.norm(offset) < HOME_RADIUS_M)

    # --- pickling: constructor arguments plus the full simulation and task state ------------

    def __getstate__(self) -> dict[str, Any]:
        state_spec = mujoco.mjtState.mjSTATE_INTEGRATION
        physics = np.empty(mujoco.mj_stateSize(self.model, state_spec))
        mujoco.mj_getState(self.model, self.data, physics, state_spec)
        return {
            "init_kwargs": self._init_kwargs,
            "physics": physics,
            "model": {name: getattr(self.model, name).copy() for name in self.mutable_model_fields},
            "np_random": None if self._np_random is None else self._np_random.bit_generator.state,
            "n_primitives": self._n_primitives,
            "previous_action": self._previous_action,
            "task_state": self._task_state(),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state["init_kwargs"])  # type: ignore[misc]
        for name, value in state["model"].items():
            getattr(self.model, name)[:] = value
        mujoco.mj_setState(
            self.model, self.data, state["physics"], mujoco.mjtState.mjSTATE_INTEGRATION
        )
        mujoco.mj_forward(self.model, self.data)
        if state["np_random"] is not None:
            rng = np.random.Generator(np.random.PCG64())
            rng.bit_generator.state = state["np_random"]
            self._np_random = rng
        self._n_primitives = state["n_primitives"]
        self._previous_action = state["previous_action"]
        self._set_task_state(state["task_state"])

    def _task_state(self) -> dict[str, Any]:
        """Picklable task bookkeeping: the attributes named in ``*_state_attributes``."""
        return {
            "env": {
                name: copy.deepcopy(getattr(self, name)) for name in self.task_state_attributes
            },
            "scene": {
                name: copy.deepcopy(getattr(self.scene, name))
                for name in self.scene_state_attributes
            },
        }

    def _set_task_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`_task_state` returned."""
        for name, value in state["env"].items():
            setattr(self, name, value)
        for name, value in state["scene"].items():
            setattr(self.scene, name, value)
        # The scene draws its dispenser jitter from the env's generator, as after reset.
        self.scene.rng = self.np_random
