"""``MPGrammar/KitchenPrimitivesSymbolic-v0``: the kitchen task without physics.

The state is what ``envs.kitchen.env`` reads from the kitchen: the hand's place (home or a
subtask's handle), whether the gripper is closed, and which subtasks the kitchen counts as
completed. Masks come from ``envs.kitchen.logic.feasible_mask`` and outcomes from
``envs.kitchen.logic.kitchen_outcome``, the physics env's own functions; the subtask set is
drawn at reset by ``envs.kitchen.logic.random_order`` from the env's generator, as in physics.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError
from envs.kitchen.logic import (
    HOME,
    KITCHEN_PRIMITIVES,
    PRIMITIVE_SUBTASK,
    PRIMITIVES_PER_SUBTASK_BUDGET,
    SUBTASKS,
    KitchenHand,
    blocked_subtasks,
    check_tasks,
    feasible_mask,
    kitchen_outcome,
    random_order,
    task_arguments,
    valid_sequences,
)
from envs.kitchen.observation import SYMBOLIC_FIELDS, encode_symbolic, observation_layout
from envs.layout import ObservationLayout
from envs.logic import Outcome
from envs.symbolic import SymbolicEnv


class KitchenPrimitivesSymbolicEnv(SymbolicEnv):
    """The kitchen task's twin: the physics env's actions, masks, rewards and observation
    space, without MuJoCo or gymnasium-robotics.

    ## Description
    ``MPGrammar/KitchenPrimitives-v0`` (``envs.kitchen.env.KitchenPrimitivesEnv``) with each
    primitive executed symbolically: ``reach_<s>`` puts the hand at subtask ``s``'s handle,
    ``<verb>_<s>`` completes ``s``, ``retreat_<s>`` returns home, ``close`` / ``open`` close
    and open the gripper.

    ## Action Space
    ``Discrete(23)``, the physics env's primitives in its order (``primitive_names``).

    ## Observation Space
    The physics env's ``Box((83,), float64)``. Filled: ``hand_place``, ``tasks``,
    ``completed``, ``previous_primitive`` and ``progress``; the joint entries are 0.

    ## Rewards
    The physics env's (``kitchen_outcome``): +1 (term ``"subtasks"``) per asked subtask
    completed.

    ## Starting State
    Hand at home, gripper open, nothing completed; the subtask set is ``tasks``, or
    ``n_tasks`` of the seven drawn from the ``reset`` seed (the physics env's draw), or
    ``reset(options={"tasks": [...]})`` for one episode.

    ## Episode End
    As in physics: terminated with success once every asked subtask is completed and the hand
    is home and open, without success when every subtask left is blocked by the open hinge
    door; truncated after ``max_primitives`` (default 6 per asked subtask).

    ## Arguments
    ``gym.make("MPGrammar/KitchenPrimitivesSymbolic-v0", tasks=None, n_tasks=4,
    max_primitives=None)``. ``info`` of ``step`` also holds ``tasks``, ``tasks_to_complete``,
    ``step_task_completions`` and ``episode_task_completions``, as in physics.
    """

    task = "kitchen"
    primitive_order = KITCHEN_PRIMITIVES
    symbolic_fields = SYMBOLIC_FIELDS

    def __init__(
        self,
        tasks: list[str] | tuple[str, ...] | None = None,
        n_tasks: int = 4,
        max_primitives: int | None = None,
    ) -> None:
        self._fixed_tasks, self.n_tasks = task_arguments(
            tasks, n_tasks, "KitchenPrimitivesSymbolicEnv"
        )
        super().__init__(max_primitives or PRIMITIVES_PER_SUBTASK_BUDGET * self.n_tasks)
        self.tasks: tuple[str, ...] = self._fixed_tasks or SUBTASKS[: self.n_tasks]
        self.place = HOME
        self.gripper_closed = False
        self.completed: list[str] = []

    def valid_sequences(self) -> tuple[tuple[str, ...], ...]:
        """Every primitive sequence that completes this env's task from some reset."""
        return valid_sequences(self.n_tasks, self._fixed_tasks)

    def _observation_layout(self) -> ObservationLayout:
        return observation_layout()

    def _reset_task(self, options: dict[str, Any] | None) -> None:
        # The physics scene's reset first draws the kitchen's own noise seed from the env's
        # generator (``envs.kitchen.scene.KitchenScene.reset``); drawing it here too makes a
        # reset seed ask for the same subtask set in the twin as in physics.
        self.np_random.integers(2**31 - 1)
        asked = (options or {}).get("tasks")
        try:
            episode_tasks = check_tasks(asked) if asked is not None else None
        except ValueError as error:
            raise EnvError(f"KitchenPrimitivesSymbolicEnv.reset: {error}") from None
        if episode_tasks is not None:
            self.tasks = episode_tasks
        elif self._fixed_tasks is not None:
            self.tasks = self._fixed_tasks
        else:
            self.tasks = check_tasks(random_order(self.np_random, self.n_tasks))
        self.place = HOME
        self.gripper_closed = False
        self.completed = []
        self._completed_before: tuple[str, ...] = ()
        self._step_completions: tuple[str, ...] = ()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        info["tasks"] = self.tasks
        return obs, info

    def _apply(self, name: str) -> None:
        if name == "close":
            self.gripper_closed = True
        elif name == "open":
            self.gripper_closed = False
        elif name.startswith("reach_"):
            self.place = PRIMITIVE_SUBTASK[name]
        elif name.startswith("retreat_"):
            self.place = HOME
        elif PRIMITIVE_SUBTASK[name] not in self.completed:
            self.completed.append(PRIMITIVE_SUBTASK[name])

    def _evaluate(self) -> Outcome:
        completed = tuple(self.completed)
        home_and_open = self.place == HOME and not self.gripper_closed
        outcome = kitchen_outcome(self.tasks, self._completed_before, completed, home_and_open)
        self._step_completions = tuple(c for c in completed if c not in self._completed_before)
        self._completed_before = completed
        return outcome

    def _step_info(self) -> dict[str, Any]:
        return {
            "tasks": self.tasks,
            "tasks_to_complete": tuple(t for t in self.tasks if t not in self.completed),
            "step_task_completions": self._step_completions,
            "episode_task_completions": tuple(self.completed),
        }

    def _feasible(self) -> NDArray[np.bool_]:
        remaining = [t for t in self.tasks if t not in self.completed]
        hand = KitchenHand(self.place, self.gripper_closed)
        return feasible_mask(
            self.primitive_names, hand, remaining, blocked_subtasks(self.completed)
        )

    def _symbolic_obs(self) -> NDArray[np.float64]:
        return encode_symbolic(self.layout, self.place, self.tasks, self.completed)
