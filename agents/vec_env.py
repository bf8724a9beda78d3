"""An SB3 ``VecEnv`` over :class:`envs.vector.GroupedVectorEnv`: PPO training on both cores.

SB3's algorithms collect rollouts through their own ``VecEnv`` API (``step_async`` /
``step_wait`` returning ``(obs, rewards, dones, infos)`` with a list of info dicts, autoreset
inside the env with ``infos[i]["terminal_observation"]`` and ``"TimeLimit.truncated"``,
``env_method``, ``get_attr``, ``set_attr``, ``env_is_wrapped`` with ``indices``).
:class:`GroupedVecEnv` gives that API over a :class:`envs.vector.GroupedVectorEnv` whose
workers each step a group of envs, so ``MaskablePPO`` (``env_method("action_masks")``) and
``PPO`` train on several cores without SB3's one-process-per-env ``SubprocVecEnv``.

How. Each env is wrapped, inside its worker, by an adapter that does what SB3's
``SubprocVecEnv`` worker does at every step: on the end of an episode it records the final
observation and the time-limit flag in the info and resets at once; it reports the step to the
Gymnasium vector env as not done (so that env never resets it again) and hands SB3's info, the
``done`` flag and the reset info back as one opaque value (the vector env's batched info dicts
would coerce their types). ``env_method``, ``get_attr``, ``set_attr`` and ``env_is_wrapped`` are
adapter methods called on every env through ``GroupedVectorEnv.call``; each adapter knows its
env index and acts only when it is among ``indices``. The vector env steps synchronously (SB3's
rollout loop waits for every env anyway); ``reset`` seeds env ``i`` with SB3's ``seed + i``.
Reset options must be the same for every env (the grouped env takes one ``options``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

from agents.errors import AgentError
from envs.vector import GroupedVectorEnv

EnvFn = Callable[[], gym.Env]
BACKENDS = ("dummy", "subproc", "grouped")
PAYLOAD_KEY = "sb3"


@dataclass(frozen=True, slots=True)
class _Step:
    """What one env's step means to SB3 (carried through the vector env's info untouched)."""

    info: dict[str, Any]
    done: bool
    reset_info: dict[str, Any] | None


class _SB3Adapter(gym.Wrapper):
    """Inside a worker: SB3's autoreset per step, and the remote calls of :class:`GroupedVecEnv`."""

    def __init__(self, env: gym.Env, index: int) -> None:
        super().__init__(env)
        self.index = index

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        return obs, {PAYLOAD_KEY: _Step({}, False, info)}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        done = bool(terminated or truncated)
        info = {**info, "TimeLimit.truncated": bool(truncated and not terminated)}
        reset_info = None
        if done:
            info["terminal_observation"] = obs
            obs, reset_info = self.env.reset()
        return obs, float(reward), False, False, {PAYLOAD_KEY: _Step(info, done, reset_info)}

    def sb3_get_attr(self, name: str) -> Any:
        return self.env.get_wrapper_attr(name)

    def sb3_set_attr(self, name: str, value: Any, targets: frozenset[int]) -> None:
        if self.index in targets:
            setattr(self.env, name, value)

    def sb3_env_method(
        self, name: str, args: tuple[Any, ...], kwargs: dict[str, Any], targets: frozenset[int]
    ) -> Any:
        if self.index not in targets:
            return None
        return self.env.get_wrapper_attr(name)(*args, **kwargs)

    def sb3_is_wrapped(self, wrapper_class: type[gym.Wrapper]) -> bool:
        return is_wrapped(self.env, wrapper_class)


def _adapted(env_fn: EnvFn, index: int) -> gym.Env:
    return _SB3Adapter(env_fn(), index)


class GroupedVecEnv(VecEnv):
    """SB3's ``VecEnv`` API over a :class:`envs.vector.GroupedVectorEnv` (module docstring).

    Args:
        env_fns: functions that create the envs (cloudpickled to the workers, so lambdas work).
        num_workers: worker processes; env ``i`` is in group ``i * num_workers // len(env_fns)``.
        context: a ``multiprocessing`` start method, or None for the platform's default.
    """

    def __init__(
        self, env_fns: Sequence[EnvFn], num_workers: int = 2, context: str | None = None
    ) -> None:
        adapted = [partial(_adapted, fn, i) for i, fn in enumerate(env_fns)]
        self.vector = GroupedVectorEnv(adapted, num_workers=num_workers, context=context)
        self._actions: np.ndarray | None = None
        super().__init__(
            len(env_fns), self.vector.single_observation_space, self.vector.single_action_space
        )

    def reset(self) -> Any:
        options = self._options[0]
        if any(o != options for o in self._options):
            raise AgentError("GroupedVecEnv takes the same reset options for every env")
        obs, infos = self.vector.reset(seed=list(self._seeds), options=options or None)
        self.reset_infos = [step.reset_info or {} for step in infos[PAYLOAD_KEY]]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise AgentError("step_wait without step_async")
        obs, rewards, _, _, infos = self.vector.step(self._actions)
        self._actions = None
        steps: Sequence[_Step] = infos[PAYLOAD_KEY]
        for i, step in enumerate(steps):
            if step.reset_info is not None:
                self.reset_infos[i] = step.reset_info
        dones = np.array([step.done for step in steps], dtype=bool)
        return obs, rewards.astype(np.float32), dones, [step.info for step in steps]

    def close(self) -> None:
        self.vector.close()

    def _targets(self, indices: VecEnvIndices) -> list[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        values = self.vector.call("sb3_get_attr", attr_name)
        return [values[i] for i in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self.vector.call("sb3_set_attr", attr_name, value, frozenset(self._targets(indices)))

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        targets = self._targets(indices)
        values = self.vector.call(
            "sb3_env_method", method_name, method_args, method_kwargs, frozenset(targets)
        )
        return [values[i] for i in targets]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        values = self.vector.call("sb3_is_wrapped", wrapper_class)
        return [bool(values[i]) for i in self._targets(indices)]


def make_vec_env(
    env_fn: EnvFn, n_envs: int, backend: str = "grouped", num_workers: int = 2
) -> VecEnv:
    """``n_envs`` copies of ``env_fn()`` as an SB3 ``VecEnv``.

    Args:
        env_fn: creates one env (picklable by cloudpickle for the multi-process backends).
        n_envs: the number of envs.
        backend: ``dummy`` (SB3's ``DummyVecEnv``: all in this process), ``subproc`` (SB3's
            ``SubprocVecEnv``: one process per env, ``fork``ed) or ``grouped``
            (:class:`GroupedVecEnv`: ``num_workers`` processes, each stepping a group).
        num_workers: worker processes of the grouped backend (at most ``n_envs``).

    Raises:
        AgentError: an unknown backend or fewer than one env.
    """
    if n_envs < 1:
        raise AgentError(f"n_envs must be >= 1, got {n_envs}")
    if backend == "dummy":
        return DummyVecEnv([env_fn] * n_envs)
    if backend == "subproc":
        return SubprocVecEnv([env_fn] * n_envs, start_method="fork")
    if backend == "grouped":
        return GroupedVecEnv([env_fn] * n_envs, num_workers=min(num_workers, n_envs))
    raise AgentError(f"unknown vec env backend {backend!r} (choose from {', '.join(BACKENDS)})")
