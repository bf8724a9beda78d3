"""The episode bookkeeping every primitive-level env shares, with physics or without.

:class:`PrimitiveEpisode` is the common base of ``envs.base.PrimitiveEnv`` (MuJoCo) and
``envs.symbolic.SymbolicEnv`` (the twins): one step is one primitive, an infeasible primitive is
a counted no-op, the episode is truncated after ``max_primitives``, and ``info`` holds the same
entries in both. How a primitive runs and how the task judges it stay with the subclasses. No
MuJoCo here: the twins must run without it.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError
from envs.layout import ObservationLayout
from envs.logic import Outcome
from envs.registry import get_task


class PrimitiveEpisode(gym.Env[NDArray[np.float64], np.int64]):
    """Base of the primitive-level envs: counting primitives, the previous action, truncation
    and the ``reset``/``step`` info. A subclass sets ``primitive_names`` and ``max_primitives``
    in its constructor (``_max_primitives`` checks the argument) and fills in ``_feasible`` and
    ``_step_info``.
    """

    action_space: gym.spaces.Discrete
    observation_space: gym.spaces.Box  # type: ignore[assignment]
    task: ClassVar[str] = ""
    primitive_order: ClassVar[tuple[str, ...]] = ()
    default_max_primitives: ClassVar[int] = 0
    primitive_names: tuple[str, ...]
    max_primitives: int
    layout: ObservationLayout
    _n_primitives: int = 0
    _previous_action: int = -1

    def _max_primitives(self, max_primitives: int | None) -> int:
        """The ``max_primitives`` argument, checked, or the task's default if None.

        Raises:
            EnvError: it is not a positive integer.
        """
        if max_primitives is not None and (
            not isinstance(max_primitives, int | np.integer) or max_primitives < 1
        ):
            raise EnvError(
                f"{type(self).__name__}: max_primitives must be a positive integer, "
                f"got {max_primitives!r}"
            )
        return int(max_primitives or self.default_max_primitives)

    def _feasible(self) -> NDArray[np.bool_]:
        """(n_actions,) feasible primitives in the current state."""
        raise NotImplementedError

    def _step_info(self) -> dict[str, Any]:
        """Task-specific entries of ``step``'s ``info``."""
        return {}

    def action_masks(self) -> NDArray[np.bool_]:
        """(n_actions,) bool: the primitives that are feasible now (MaskablePPO)."""
        return self._feasible()

    def valid_sequences(self) -> tuple[tuple[str, ...], ...]:
        """Every primitive sequence that succeeds from at least one situation this task can
        reset to, by the task's rule (``TaskSpec.language``; the sequences are finite)."""
        return get_task(self.task).language

    # --- the bookkeeping that reset and step call --------------------------------------------

    def _start_episode(self) -> None:
        """No primitive executed yet (``reset``)."""
        self._n_primitives = 0
        self._previous_action = -1

    def _reset_info(self) -> dict[str, Any]:
        """``reset``'s info: not a success yet, and the action mask."""
        return {"is_success": False, "action_mask": self.action_masks()}

    def _choose(self, action: int | np.integer) -> tuple[int, str, bool]:
        """``step``'s action as (index, primitive name, feasible now).

        Raises:
            EnvError: the action is not in the action space.
        """
        index = _action_index(action, int(self.action_space.n), type(self).__name__)
        return index, self.primitive_names[index], bool(self.action_masks()[index])

    def _episode_obs(self, obs: NDArray[np.float64]) -> None:
        """Write the episode's fields into ``obs``: ``previous_primitive`` (one-hot, all 0
        before the first step) and ``progress`` (primitives executed / ``max_primitives``)."""
        if self._previous_action >= 0:
            obs[self.layout["previous_primitive"].start + self._previous_action] = 1.0
        obs[self.layout["progress"]] = self._n_primitives / self.max_primitives

    def _count(self, action: int) -> None:
        """Count the primitive ``action`` (executed, or an infeasible no-op)."""
        self._n_primitives += 1
        self._previous_action = action

    def _conclude(
        self, name: str, feasible: bool, physics_steps: int, outcome: Outcome
    ) -> tuple[float, bool, bool, dict[str, Any]]:
        """``step``'s (reward, terminated, truncated, info) for the counted primitive ``name``
        and the task's ``outcome``."""
        truncated = not outcome.terminated and self._n_primitives >= self.max_primitives
        info: dict[str, Any] = {
            "primitive": name,
            "feasible": feasible,
            "physics_steps": physics_steps,
            "reward_terms": dict(outcome.reward_terms),
            "is_success": outcome.success,
            "reason": outcome.reason,
            "action_mask": self.action_masks(),
            **self._step_info(),
        }
        return outcome.reward, outcome.terminated, truncated, info


def _action_index(action: Any, n_actions: int, env_name: str) -> int:
    """``action`` as an int in 0..n_actions-1 (Python or numpy integer, or a 1-element array)."""
    value = np.asarray(action)
    if value.size == 1 and np.issubdtype(value.dtype, np.integer):
        index = int(value.reshape(()))
        if 0 <= index < n_actions:
            return index
    raise EnvError(f"{env_name}.step: action {action!r} is not in 0..{n_actions - 1}")
