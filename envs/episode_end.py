"""A task env's episode ends where the env ends it, under the ``TimeLimit`` of ``gym.make``.

Every task env and twin is registered with its task's ``max_episode_steps``
(``envs.registry.TaskSpec``), as Gymnasium's own envs are, so that tools reading ``env.spec`` see
the limit; ``gym.make`` therefore wraps it in Gymnasium's ``TimeLimit``. The envs truncate
themselves after ``max_primitives`` primitives (their progress observation counts against it)
and never report a step both terminated and truncated. The ``TimeLimit`` alone would change two
things: a step that terminates at the limit would come back truncated too, and an env whose own
limit its arguments raised (``max_primitives=20``; the kitchen's ``n_tasks=7``) would be cut at
the registered one. :class:`EnvEpisodeEnd`, the last wrapper ``gym.make`` adds
(``EnvSpec.additional_wrappers``), restores the first and refuses the second.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym

from envs.errors import EnvError


class EnvEpisodeEnd(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """The env's own end of an episode through the ``TimeLimit`` below: a terminated step is not
    also truncated (as the env reports it), and the limit may not be below the env's own.

    Args:
        env: a task env as ``gym.make`` wrapped it (``TimeLimit`` outermost, or none with
            ``max_episode_steps=-1``).

    Raises:
        EnvError: the env's own ``max_primitives`` is above the ``TimeLimit``'s limit (give
            ``gym.make`` a smaller ``max_primitives`` to end episodes sooner, or
            ``max_episode_steps`` of at least it to let them run).
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        limit = env.spec.max_episode_steps if env.spec is not None else None
        own = getattr(env.unwrapped, "max_primitives", None)
        if limit is not None and own is not None and own > limit:
            name = env.spec.id if env.spec is not None else type(env.unwrapped).__name__
            raise EnvError(
                f"{name}: the env ends its episodes after {own} primitives (max_primitives), "
                f"gym.make's TimeLimit after {limit}: give max_primitives={limit} to end them "
                f"sooner, or max_episode_steps={own} to let them run"
            )

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated and not terminated, info
