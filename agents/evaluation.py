"""One evaluation loop for every agent: success with a Wilson interval, returns, coverage, costs.

An agent is anything with an SB3-like ``predict(observation, state=None, episode_start=None,
deterministic=False, action_masks=None) -> (action, state)``, a bool ``uses_masks`` (pass it the
env's ``action_masks()``) and optionally ``wrap_env(env) -> env`` (the grammar-masked agent
puts its mask wrapper around the env). :class:`agents.pcfg_policy.PCFGPolicy` and
:class:`agents.gating.GatingAgent` are such agents.

Costs. Every ``env.step`` is one env step (one primitive); the physics steps are the sum of
``info["physics_steps"]`` (the ``mj_step`` calls the primitive took) over the steps.
"""

from __future__ import annotations

import math
import time
from collections.abc import Collection, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

PHYSICS_STEPS_KEY = "physics_steps"
Z_95 = 1.959963984540054


class Agent(Protocol):
    @property
    def uses_masks(self) -> bool: ...

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
        action_masks: Any = None,
    ) -> tuple[Any, Any]: ...


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval for a binomial proportion (95% by default).

    Returns:
        ``(low, high)``; ``(0, 1)`` for no trials.
    """
    if trials <= 0:
        return 0.0, 1.0
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def paired_difference_interval(
    first: Sequence[bool], second: Sequence[bool], z: float = Z_95
) -> tuple[float, float, float]:
    """The difference of two success rates measured on the same episodes (reset seeds), with
    Newcombe's interval for paired proportions (1998, *Statistics in Medicine* 17:2635, method
    10: the two rates' Wilson intervals combined with the pairs' phi correlation, its
    numerator ad - bc reduced by n/2 when positive as he does; phi = 0 when a margin is empty).

    Args:
        first, second: each episode's success for the two agents, in the same order.

    Returns:
        ``(difference, low, high)``: first's rate minus second's, and its 95% interval.

    Raises:
        ValueError: the sequences differ in length or are empty.
    """
    if len(first) != len(second) or not first:
        raise ValueError(
            f"paired outcomes of equal, positive length needed: {len(first)}, {len(second)}"
        )
    n = len(first)
    both = sum(1 for x, y in zip(first, second, strict=True) if x and y)
    only_first = sum(1 for x, y in zip(first, second, strict=True) if x and not y)
    only_second = sum(1 for x, y in zip(first, second, strict=True) if y and not x)
    neither = n - both - only_first - only_second
    p1, p2 = (both + only_first) / n, (both + only_second) / n
    l1, u1 = wilson_interval(both + only_first, n, z)
    l2, u2 = wilson_interval(both + only_second, n, z)
    margins = (
        (both + only_first)
        * (only_second + neither)
        * (both + only_second)
        * (only_first + neither)
    )
    # Newcombe's phi: ad - bc, reduced by n/2 when positive (0 if it is below n/2)
    cross = both * neither - only_first * only_second
    corrected = cross - n / 2 if cross > n / 2 else min(cross, 0)
    phi = corrected / math.sqrt(margins) if margins else 0.0
    delta = math.sqrt(max(0.0, (p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2))
    epsilon = math.sqrt(max(0.0, (u1 - p1) ** 2 - 2 * phi * (u1 - p1) * (p2 - l2) + (p2 - l2) ** 2))
    difference = p1 - p2
    return difference, max(-1.0, difference - delta), min(1.0, difference + epsilon)


@dataclass(frozen=True, slots=True)
class EvaluationResult:
    """What :func:`evaluate_agent` measured.

    Attributes:
        episodes: episodes run.
        successes: episodes that ended with ``info["is_success"]``.
        success_rate, success_low, success_high: the rate and its 95% Wilson interval.
        mean_return: undiscounted return, averaged over episodes.
        mean_length: primitives per episode, averaged.
        distinct_successful: distinct primitive sequences of successful episodes.
        distinct_valid: how many sentences of the task's valid language successful episodes
            covered (see :func:`covered_sentences`).
        language_size: the size of the task's valid language (0 when not given).
        env_steps: primitives executed over all episodes.
        physics_steps: physics steps over all episodes.
        wall_clock_s: seconds the evaluation took.
    """

    episodes: int
    successes: int
    success_rate: float
    success_low: float
    success_high: float
    mean_return: float
    mean_length: float
    distinct_successful: int
    distinct_valid: int
    language_size: int
    env_steps: int
    physics_steps: int
    wall_clock_s: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def covered_sentences(
    successful: Collection[tuple[str, ...]], language: Collection[tuple[str, ...]]
) -> set[tuple[str, ...]]:
    """The sentences of ``language`` that some successful sequence is a prefix of.

    A prefix counts because an env may end the episode at success before a sentence's
    trailing primitives (the toolbox ends when the eighth item is handed over, before the last
    ``home``).
    """
    return {
        sentence
        for sentence in language
        for sequence in successful
        if tuple(sentence[: len(sequence)]) == tuple(sequence)
    }


def episode_masks(env: gym.Env) -> np.ndarray:
    """``(n_actions,)`` bool: the outermost ``action_masks()`` of the (wrapped) env."""
    return np.asarray(env.get_wrapper_attr("action_masks")(), dtype=bool)


@dataclass(frozen=True, slots=True)
class Episode:
    """One episode of an agent.

    Attributes:
        sequence: the primitives executed, by name.
        total_reward: the undiscounted return.
        success: the last step's ``info["is_success"]``.
        physics_steps: the sum of ``info["physics_steps"]`` over the steps.
    """

    sequence: tuple[str, ...]
    total_reward: float
    success: bool
    physics_steps: int


def run_episode(agent: Agent, env: gym.Env, seed: int, deterministic: bool = False) -> Episode:
    """One episode of ``agent`` in ``env`` (already wrapped by the agent's ``wrap_env``) from
    ``env.reset(seed=seed)``, masks passed when the agent ``uses_masks``."""
    names = tuple(env.unwrapped.primitive_names)  # type: ignore[attr-defined]
    obs, _ = env.reset(seed=seed)
    state: Any = None
    start = True
    done = False
    total = 0.0
    physics_steps = 0
    sequence: list[str] = []
    info: dict[str, Any] = {}
    while not done:
        masks = episode_masks(env) if agent.uses_masks else None
        action, state = agent.predict(
            obs,
            state=state,
            episode_start=np.array([start]),
            deterministic=deterministic,
            action_masks=masks,
        )
        start = False
        action = int(np.asarray(action).reshape(-1)[0])
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        sequence.append(names[action])
        physics_steps += int(info.get(PHYSICS_STEPS_KEY, 0))
        done = terminated or truncated
    return Episode(tuple(sequence), total, bool(info.get("is_success", False)), physics_steps)


def evaluate_agent(
    agent: Agent,
    env: gym.Env,
    episodes: int,
    seed: int,
    deterministic: bool = False,
    language: Collection[tuple[str, ...]] = (),
) -> EvaluationResult:
    """Run ``episodes`` episodes of ``agent`` in ``env`` and measure them.

    Episode ``i`` starts from ``env.reset(seed=seed + i)``, so two agents evaluated with the
    same seed meet the same initial states.

    Args:
        agent: see the module docstring; if it has ``wrap_env``, ``env`` is wrapped first.
        env: a primitive-level env (``unwrapped.primitive_names``, ``info["is_success"]``).
        episodes: number of episodes, >= 1.
        seed: the first episode's reset seed.
        deterministic: greedy actions.
        language: the task's valid primitive sequences (for the coverage columns).
    """
    started = time.perf_counter()
    wrap = getattr(agent, "wrap_env", None)
    if wrap is not None:
        env = wrap(env)
    valid = {tuple(s) for s in language}
    successes = env_steps = physics_steps = 0
    returns: list[float] = []
    lengths: list[int] = []
    successful: set[tuple[str, ...]] = set()
    for episode in range(episodes):
        run = run_episode(agent, env, seed + episode, deterministic)
        returns.append(run.total_reward)
        lengths.append(len(run.sequence))
        env_steps += len(run.sequence)
        physics_steps += run.physics_steps
        if run.success:
            successes += 1
            successful.add(run.sequence)
    low, high = wilson_interval(successes, episodes)
    return EvaluationResult(
        episodes=episodes,
        successes=successes,
        success_rate=successes / episodes,
        success_low=low,
        success_high=high,
        mean_return=float(np.mean(returns)),
        mean_length=float(np.mean(lengths)),
        distinct_successful=len(successful),
        distinct_valid=len(covered_sentences(successful, valid)),
        language_size=len(valid),
        env_steps=env_steps,
        physics_steps=physics_steps,
        wall_clock_s=time.perf_counter() - started,
    )
