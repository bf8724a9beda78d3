"""The sequences an agent produces, for agents whose language is not a property of the policy.

The sequence agents (PCFG, beam, replay, n-gram) enumerate theirs exactly with
``language(max_length)`` (:meth:`agents.sequence_policy.SentenceModel.language`). A BC or PPO
policy chooses from observations, so its language depends on what the env returns: sample it by
rolling the agent out, closed loop with masks, from seeded resets.
"""

from __future__ import annotations

from collections import Counter

import gymnasium as gym

from agents.evaluation import Agent, run_episode
from agents.sequence_policy import Language


def rollout_language(
    agent: Agent, env: gym.Env, episodes: int, seed: int, deterministic: bool = False
) -> Language:
    """The empirical distribution of the primitive sequences of ``episodes`` episodes.

    Episode ``i`` starts from ``env.reset(seed=seed + i)`` (the env is first wrapped by the
    agent's ``wrap_env`` if it has one). A sequence is what the episode executed, up to the
    env's end of the episode (success, failure or truncation).

    Returns:
        sequence (primitive names) -> relative frequency over the episodes.
    """
    wrap = getattr(agent, "wrap_env", None)
    if wrap is not None:
        env = wrap(env)
    counts = Counter(
        run_episode(agent, env, seed + i, deterministic).sequence for i in range(episodes)
    )
    return {sequence: count / episodes for sequence, count in counts.items()}
