"""``MPGrammar/KitchenPrimitives-v0``: gymnasium-robotics' FrankaKitchen, one primitive per step."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.base import ObservationLayout, PrimitiveEnv
from envs.errors import EnvError
from envs.executor import conditioned_targets
from envs.kitchen.logic import (
    KITCHEN_PRIMITIVES,
    PRIMITIVES_PER_SUBTASK_BUDGET,
    SUBTASKS,
    blocked_subtasks,
    check_tasks,
    feasible_mask,
    kitchen_outcome,
    random_order,
    task_arguments,
    valid_sequences,
)
from envs.kitchen.observation import N_OBJECT_QPOS, encode_symbolic, observation_layout
from envs.kitchen.scene import N_ARM, KitchenScene
from envs.logic import Outcome

DATA_DIR = Path(__file__).parent / "data"
LIBRARY_PATH = DATA_DIR / "library.npz"


class KitchenPrimitivesEnv(PrimitiveEnv):
    """FrankaKitchen at the primitive level: do a set of kitchen subtasks in a valid order.

    ## Description
    gymnasium-robotics' ``FrankaKitchen-v1`` itself (the D4RL / Relay Policy Learning kitchen:
    a 9-DoF Franka Panda with a microwave, a kettle, a light switch, a slide and a hinge
    cabinet, and an oven's burner knobs), sequenced by movement primitives. Each step executes
    one primitive: its ProMP conditioned on the current joint state and on its demonstrated end
    state, tracked through the kitchen's own 9-D joint-velocity actions, one kitchen step
    (40 physics steps of 2 ms) per control update (``envs/kitchen/scene.py`` says why this
    rate and how the tracking works). A reset asks for a set of subtasks; each is done by the
    five primitives ``reach_<s> close <verb>_<s> open retreat_<s>``, in any order except that
    the slide cabinet and the top burner must come before the hinge cabinet (its open door
    blocks both; ``envs.kitchen.logic.MUST_PRECEDE``).

    ## Action Space
    ``Discrete(23)``; action ``i`` executes ``env.unwrapped.primitive_names[i]``:

    | Num | Primitive              | Motion                                                |
    |-----|------------------------|-------------------------------------------------------|
    | 0   | `reach_microwave`      | from home to the microwave door's handle              |
    | 1   | `pull_microwave`       | pull the door open along its arc (to about -0.8 rad)  |
    | 2   | `retreat_microwave`    | back off the handle and return home                   |
    | 3   | `reach_kettle`         | from home to the kettle's handle (from above-front)   |
    | 4   | `carry_kettle`         | lift the kettle onto the top left burner              |
    | 5   | `retreat_kettle`       | back off and return home                              |
    | 6   | `reach_light`          | from home to in front of the light switch             |
    | 7   | `push_light`           | push the switch's lever to the left                   |
    | 8   | `retreat_light`        | back off and return home                              |
    | 9   | `reach_slide`          | from home to in front of the slide door's handle      |
    | 10  | `push_slide`           | push the slide door 32 cm to the right                |
    | 11  | `retreat_slide`        | back off and return home                              |
    | 12  | `reach_hinge`          | from home to the hinge cabinet's right door handle    |
    | 13  | `pull_hinge`           | pull the door open along its arc (to about 1.4 rad)   |
    | 14  | `retreat_hinge`        | back off and return home                              |
    | 15  | `reach_top_knob`       | from home to the top burner's knob (from above)       |
    | 16  | `turn_top_knob`        | turn the knob by about -0.95 rad                      |
    | 17  | `retreat_top_knob`     | back off and return home                              |
    | 18  | `reach_bottom_knob`    | from home to the bottom burner's knob (from below)    |
    | 19  | `turn_bottom_knob`     | turn the knob by about -0.95 rad                      |
    | 20  | `retreat_bottom_knob`  | back off and return home                              |
    | 21  | `close`                | close the gripper (arm held)                          |
    | 22  | `open`                 | open the gripper (arm held)                           |

    ``action_masks()`` gives the feasible primitives (``envs.kitchen.logic.feasible_mask``)
    from the physical state: the hand's place (home, or the subtask whose handle site is
    nearest to it) and the measured finger opening. ``reach_<s>`` needs the hand at home, the
    gripper open, ``s`` asked for and not yet completed, and its handle not blocked by the open
    hinge door; ``<verb>_<s>`` the hand at ``s``, the gripper closed and ``s`` still to do;
    ``retreat_<s>`` the hand at ``s`` and the gripper open; ``close`` an open gripper away from
    home; ``open`` a closed gripper. A finished subtask's primitives (but its retreat) and those
    of subtasks not asked for are never feasible. An infeasible primitive asked for anyway is a
    no-op: no physics runs, the step still counts towards truncation, the reward is 0 and
    ``info["feasible"]`` is False.

    ## Observation Space
    ``Box((83,), float64)``; ``env.unwrapped.layout[name]`` is each entry's slice. Bounds:
    +-2 pi rad, +-100 rad/s, 0..0.16 m for the gripper, +-5 for the kitchen's joints, 0..1 for
    the symbolic entries (observations are clipped to them). The physical entries are the
    simulation's state, without the kitchen's observation noise.

    | Index | Name                 | Meaning                                                   |
    |-------|----------------------|-----------------------------------------------------------|
    | 0-6   | `arm_qpos`           | arm joint positions, rad                                  |
    | 7-13  | `arm_qvel`           | arm joint velocities, rad/s                               |
    | 14    | `gripper_opening`    | measured finger separation, m (0 closed .. 0.08 open)     |
    | 15    | `gripper_command`    | commanded finger separation, m                            |
    | 16-36 | `object_qpos`        | the kitchen's object joints (its ``qpos[9:30]``: burner   |
    |       |                      | knobs and plates, light, slide and hinge doors, microwave |
    |       |                      | door, kettle position and quaternion)                     |
    | 37-44 | `hand_place`         | one-hot: home, then the seven subtasks' handles           |
    | 45-51 | `tasks`              | 1 if subtask i (``envs.kitchen.logic.SUBTASKS`` order) is |
    |       |                      | asked for                                                 |
    | 52-58 | `completed`          | 1 if the kitchen counts subtask i as completed            |
    | 59-81 | `previous_primitive` | one-hot of the previous action (all 0 after reset)        |
    | 82    | `progress`           | primitives executed / `max_primitives`                    |

    ## Rewards
    The kitchen's own reward, restricted to the asked subtasks (term ``"subtasks"``): +1 for
    each asked subtask that the kitchen counts as completed during the primitive (its
    ``step_task_completions``: within 0.3 of the subtask's goal joint values), so an episode
    returns the number of asked subtasks done. The terms are in ``info["reward_terms"]``.

    ## Starting State
    The kitchen's own reset (deterministic: the arm in its initial posture, the doors closed,
    the knobs off, the kettle on the bottom left burner; only the kitchen's observation noise is
    seeded). Randomised at reset: the set of subtasks, ``n_tasks`` of the seven drawn uniformly
    (unless ``tasks`` fixes it; ``reset(options={"tasks": [...]})`` fixes it for one episode).

    ## Episode End
    Terminated with success once the kitchen counts every asked subtask as completed (its
    ``episode_task_completions``) and the hand is back home (within 5 cm) with the gripper open
    (``info["is_success"]``); terminated without success when the hand is home and open and
    every subtask left is blocked by the open hinge door (``info["reason"] == "blocked"``: no
    primitive would be feasible). Truncated after ``max_primitives`` primitives (default 6 per
    asked subtask), and at once when the simulation becomes unstable (a MuJoCo warning or NaN;
    ``info["sim_error"]``).

    ## Arguments
    ``gym.make("MPGrammar/KitchenPrimitives-v0", tasks=None, n_tasks=4, render_mode=None,
    max_primitives=None, library_path=None, width=320, height=240, camera="closeup")``:
    ``tasks`` a list of subtask names (kitchen spelling, e.g. ``["microwave", "kettle"]``) asked
    for in every episode, else ``n_tasks`` drawn per reset; ``render_mode`` ``None`` or
    ``"rgb_array"``; ``library_path`` another primitive library (default: the shipped
    ``envs/kitchen/data/library.npz``, loaded once per process); ``camera`` a camera of
    the kitchen model (``"left_cap"``, ``"right_cap"``) or ``"closeup"`` (the kitchen's own
    default view). ``info`` of ``step`` holds ``primitive``, ``feasible``, ``physics_steps``,
    ``reward_terms``, ``is_success``, ``reason``, ``action_mask``, ``tasks`` (asked),
    ``tasks_to_complete`` (asked, not yet completed), ``step_task_completions`` (completed
    during this primitive) and ``episode_task_completions`` (the kitchen's list).
    """

    task = "kitchen"
    primitive_order = KITCHEN_PRIMITIVES
    # The kitchen's own default camera (gymnasium-robotics' franka_env.DEFAULT_CAMERA_CONFIG).
    closeup_lookat = (-0.2, 0.5, 2.0)
    closeup_view = (2.2, 70.0, -35.0)
    mutable_model_fields = ()
    task_state_attributes = ("tasks", "_completed_before", "_outcome", "_episode_tasks")
    scene_state_attributes = ("kitchen_state",)

    def __init__(
        self,
        tasks: list[str] | tuple[str, ...] | None = None,
        n_tasks: int = 4,
        render_mode: str | None = None,
        max_primitives: int | None = None,
        library_path: str | None = None,
        width: int = 320,
        height: int = 240,
        camera: str = "closeup",
    ) -> None:
        self._fixed_tasks, self.n_tasks = task_arguments(tasks, n_tasks, "KitchenPrimitivesEnv")
        super().__init__(
            render_mode,
            max_primitives or PRIMITIVES_PER_SUBTASK_BUDGET * self.n_tasks,
            library_path or str(LIBRARY_PATH),
            width,
            height,
            camera,
        )
        init_kwargs: dict[str, Any] = self._init_kwargs
        init_kwargs.update(
            tasks=list(self._fixed_tasks) if self._fixed_tasks else None, n_tasks=n_tasks
        )
        init_kwargs.update(max_primitives=max_primitives, library_path=library_path)

    # --- the language --------------------------------------------------------------------------

    def valid_sequences(self) -> tuple[tuple[str, ...], ...]:
        """Every primitive sequence that completes this env's task from some reset."""
        return valid_sequences(self.n_tasks, self._fixed_tasks)

    # --- hooks -----------------------------------------------------------------------------------

    def _make_scene(self) -> KitchenScene:
        return KitchenScene()

    def _home_hand_position(self) -> NDArray[np.float64]:
        return self.scene.home_hand_position()

    def _observation_layout(self) -> ObservationLayout:
        return observation_layout()

    def _init_task(self) -> None:
        self.tasks: tuple[str, ...] = self._fixed_tasks or SUBTASKS[: self.n_tasks]
        self._episode_tasks: tuple[str, ...] | None = None
        self._completed_before: tuple[str, ...] = ()
        self._step_completions: tuple[str, ...] = ()
        self._outcome = Outcome()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        tasks = (options or {}).get("tasks")
        try:
            self._episode_tasks = check_tasks(tasks) if tasks is not None else None
        except ValueError as error:
            raise EnvError(f"KitchenPrimitivesEnv.reset: {error}") from None
        obs, info = super().reset(seed=seed, options=options)
        info["tasks"] = self.tasks
        return obs, info

    def _reset_task(self) -> None:
        if self._episode_tasks is not None:
            self.tasks = self._episode_tasks
        elif self._fixed_tasks is not None:
            self.tasks = self._fixed_tasks
        else:
            self.tasks = check_tasks(random_order(self.np_random, self.n_tasks))
        self._completed_before = ()
        self._outcome = Outcome()

    def _execute(self, action: int) -> tuple[int, str]:
        scene = self.scene
        primitive = self._primitives[action]
        start = scene.robot_state()
        targets = conditioned_targets(primitive, start[primitive.dofs], scene.control_dt)
        reference = np.repeat(start[None], len(targets) + 1, axis=0)
        reference[1:, primitive.dofs] = targets
        physics_steps = scene.track(reference)
        return physics_steps, self._sim_error()

    def _reward(self) -> dict[str, float]:
        completed = self.scene.completed()
        self._outcome = kitchen_outcome(
            self.tasks, self._completed_before, completed, self._hand_home_and_open()
        )
        self._step_completions = tuple(c for c in completed if c not in self._completed_before)
        self._completed_before = completed
        return dict(self._outcome.reward_terms)

    def _step_info(self) -> dict[str, Any]:
        completed = self.scene.completed()
        return {
            "tasks": self.tasks,
            "tasks_to_complete": tuple(t for t in self.tasks if t not in completed),
            "step_task_completions": self._step_completions,
            "episode_task_completions": completed,
        }

    def _feasible(self) -> NDArray[np.bool_]:
        completed = self.scene.completed()
        remaining = [t for t in self.tasks if t not in completed]
        return feasible_mask(
            self.primitive_names, self.scene.hand(), remaining, blocked_subtasks(completed)
        )

    def _get_obs(self) -> NDArray[np.float64]:
        scene = self.scene
        obs = encode_symbolic(self.layout, scene.hand().place, self.tasks, scene.completed())
        self._robot_obs(obs)
        obs[self.layout["object_qpos"]] = self.data.qpos[N_ARM + 2 : N_ARM + 2 + N_OBJECT_QPOS]
        return obs

    # --- the hand ----------------------------------------------------------------------------

    def _gripper_closed(self) -> bool:
        """The measured finger separation is at most the scene's open threshold."""
        return not self.scene.gripper_open()

    def _hand_home_and_open(self) -> bool:
        return self.scene.hand_at_home() and self.scene.gripper_open()
