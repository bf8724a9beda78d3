"""Physics-free twins of the primitive-level tasks: the task's own logic, masks and rewards.

A twin (``MPGrammar/<Task>Symbolic-vN``, registered beside each task that names one in its
``TaskSpec.twin_entry_point``) steps a symbolic state instead of MuJoCo: each primitive changes
a few facts (where the arm is, what is held, which cell a stone lies in, which items the person
has taken), and the task's own functions of ``envs/<task>/logic.py`` turn those facts into the
feasibility mask and the outcome, exactly as the physics env turns the facts it reads from the
simulation into them. Its action space is the physics env's and its observation space too: the
same :class:`envs.layout.ObservationLayout`, with the task's symbolic fields
(``symbolic_fields``: flags, counts, the previous primitive, progress) written by the same
function that writes them in physics (the task's ``encode_symbolic`` in
``envs/<task>/observation.py``, and ``PrimitiveEpisode._episode_obs``) and the physical fields
(joint angles, object poses) left at 0.

What a twin is for: it bounds an agent's sample cost from below. Every primitive of the twin
does what its name says, so a policy needs at least as many decisions in physics, where a grasp
can slip, as in the twin; and a twin step costs microseconds instead of a second of physics, so
PPO can be run to 10^6 decisions in minutes. A policy trained in the twin is evaluated in
physics through :class:`SymbolicObservation`, which zeroes the physical fields of the physics
env's observation so that the policy sees what it saw in training.

Where the twin differs from physics (by design, it models the demonstrated physics only): a
grasp always holds the object at the slot the arm is at, a released object lands where the arm
is (in a board cell, back at its supply, in the handover tray, or elsewhere on the table), and
nothing falls off the table.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from envs.episode import PrimitiveEpisode
from envs.errors import EnvError
from envs.layout import ObservationLayout
from envs.logic import Outcome
from primitives.hand import GRIPPER_CLOSED_M, GRIPPER_OPEN_M


class SymbolicEnv(PrimitiveEpisode):
    """Base class of the twins: the step/reset machinery of ``envs.base.PrimitiveEnv`` without
    physics (both derive from ``envs.episode.PrimitiveEpisode``). A task's twin fills in the
    hooks ``_reset_task``, ``_feasible``, ``_apply`` (the symbolic effect of one feasible
    primitive), ``_evaluate`` (the task's :class:`Outcome` of the state after a step, as the
    physics env's ``_reward`` computes it), ``_symbolic_obs`` (the symbolic fields) and
    ``_step_info``.

    Step semantics are the physics env's: an infeasible primitive is a counted no-op with reward
    0 and ``info["feasible"] = False``; the episode is truncated after ``max_primitives``;
    ``info`` holds ``primitive``, ``feasible``, ``physics_steps`` (always 0), ``reward_terms``,
    ``is_success``, ``reason`` and ``action_mask``.

    Args:
        max_primitives: primitives after which the episode is truncated (task default if None).
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012
    #: The observation fields the twin fills; the others stay 0 (see the module docstring).
    symbolic_fields: ClassVar[tuple[str, ...]] = ()

    def __init__(self, max_primitives: int | None = None) -> None:
        name = type(self).__name__
        self.max_primitives = self._max_primitives(max_primitives)
        self.render_mode = None
        self.primitive_names: tuple[str, ...] = self.primitive_order
        self.layout = self._observation_layout()
        missing = [f for f in self.symbolic_fields if f not in self.layout.names()]
        if missing:
            raise EnvError(f"{name}: symbolic fields {missing} are not in the layout")
        self.action_space = gym.spaces.Discrete(len(self.primitive_names))
        self.observation_space = self.layout.space()
        self._start_episode()

    # --- hooks of a task ---------------------------------------------------------------------

    def _observation_layout(self) -> ObservationLayout:
        raise NotImplementedError

    def _reset_task(self, options: dict[str, Any] | None) -> None:
        """Reset the symbolic state (draw from ``self.np_random`` as the physics env does)."""
        raise NotImplementedError

    def _feasible(self) -> NDArray[np.bool_]:
        """(n_actions,) feasible primitives in the current symbolic state."""
        raise NotImplementedError

    def _apply(self, name: str) -> None:
        """Execute the feasible primitive ``name`` symbolically."""
        raise NotImplementedError

    def _evaluate(self) -> Outcome:
        """The task's outcome of the state after a step (an infeasible one too, as in physics,
        where ``_reward`` runs on the unchanged state)."""
        raise NotImplementedError

    def _symbolic_obs(self) -> NDArray[np.float64]:
        """(layout.size,) the task's symbolic fields of the current state, encoded by the
        task's function that the physics env uses too; the other entries 0
        (``previous_primitive`` and ``progress`` are the base's)."""
        raise NotImplementedError

    # --- Gymnasium API -----------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        super().reset(seed=seed)
        self._start_episode()
        self._reset_task(options)
        return self._observation(), self._reset_info()

    def step(
        self, action: int | np.integer
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        action, name, feasible = self._choose(action)
        if feasible:
            self._apply(name)
        outcome = self._evaluate()
        self._count(action)
        reward, terminated, truncated, info = self._conclude(name, feasible, 0, outcome)
        return self._observation(), reward, terminated, truncated, info

    def _observation(self) -> NDArray[np.float64]:
        obs = self._symbolic_obs()
        self._episode_obs(obs)
        return obs


def commanded_opening_m(closed: bool) -> float:
    """The ``gripper_command`` entry of a twin: the finger separation (m) that the last hand
    primitive commanded, closed or open."""
    return GRIPPER_CLOSED_M if closed else GRIPPER_OPEN_M


class SymbolicObservation(
    gym.ObservationWrapper[NDArray[np.float64], np.int64, NDArray[np.float64]]
):
    """A physics env's observation as its twin gives it: the fields not in ``fields`` set to 0.

    Put around a physics env to evaluate a policy trained in the twin (the physical fields it
    never saw vary in physics). ``action_masks`` passes through.

    Args:
        env: a primitive-level physics env with a ``layout``.
        fields: the fields to keep (the twin's ``symbolic_fields``).
    """

    def __init__(self, env: gym.Env, fields: Sequence[str]) -> None:
        super().__init__(env)
        layout: ObservationLayout = env.unwrapped.layout  # type: ignore[attr-defined]
        unknown = [f for f in fields if f not in layout.names()]
        if unknown:
            raise EnvError(f"SymbolicObservation: fields {unknown} are not in the layout")
        self.keep = np.zeros(layout.size, dtype=bool)
        for name in fields:
            self.keep[layout[name]] = True

    def observation(self, observation: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.where(self.keep, observation, 0.0)

    def action_masks(self) -> NDArray[np.bool_]:
        return self.env.unwrapped.action_masks()  # type: ignore[attr-defined]
