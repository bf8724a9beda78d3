"""The sequences an agent produces, and how they compare with a task's valid language.

The sequence agents (PCFG, beam, replay, n-gram) enumerate theirs exactly with
``language(max_length)`` (:meth:`agents.sequence_policy.SentenceModel.language`), and
:func:`score_model_language` scores it against the valid sentences exactly. A BC or PPO
policy chooses from observations, so its language depends on what the env returns: sample it by
rolling the agent out, closed loop with masks, from seeded resets (:func:`rollout_language`,
:func:`score_rollouts`).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection, Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from agents.errors import AgentError
from agents.evaluation import Agent, covered_sentences, run_episode
from agents.sequence_policy import Language, SentenceModel

SUPPORT_PREFIXES = 200_000
"""The most prefixes :func:`score_model_language` visits to enumerate a model's support."""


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


@dataclass(frozen=True, slots=True)
class LanguageScore:
    """How an agent's language compares with a task's valid language.

    Attributes:
        precision: the probability that a sentence the agent generates is valid (for a rollout
            sample: the fraction of the sampled episodes whose sequence is valid).
        recall: the fraction of the valid sentences the agent generates with positive
            probability (for a rollout sample: that some sampled episode executed).
        support_precision: the fraction of the distinct sentences of the agent's language that
            are valid, where that language is finite and could be enumerated; None otherwise.
        support_size: the number of distinct sentences of the agent's language, or None when it
            is infinite or larger than the enumeration's cap.
        method: how the score was obtained (``exact`` or ``rollouts (N episodes)``).
    """

    precision: float
    recall: float
    support_precision: float | None
    support_size: int | None
    method: str


def sentence_probability(model: SentenceModel, sentence: Sequence[str]) -> float:
    """``prod_i P(s_i | s_<i) * P(<end> | s)``: the probability the model generates
    ``sentence`` from a fresh start (0 for a primitive it does not know)."""
    index = {name: i for i, name in enumerate(model.primitive_names)}
    prefix: list[int] = []
    probability = 1.0
    for name in sentence:
        if name not in index:
            return 0.0
        probs, _ = model.distribution(prefix)
        probability *= float(probs[index[name]])
        if probability <= 0.0:
            return 0.0
        prefix.append(index[name])
    return probability * model.distribution(prefix)[1]


def score_model_language(
    model: SentenceModel,
    valid: Collection[tuple[str, ...]],
    max_prefixes: int = SUPPORT_PREFIXES,
) -> LanguageScore:
    """Precision and recall of a sequence model's language against ``valid``, exactly.

    Precision and recall need only the probabilities of the valid sentences (finite: the
    task's language is), so they are exact whether or not the model's own language is finite:
    the mass the model puts outside ``valid`` is ``1 - sum of P(valid sentence)``. The support
    columns need the model's whole language: they are given when :func:`bounded_support`
    enumerates it (no sentence longer than the longest valid one), None otherwise.

    Raises:
        AgentError: ``valid`` is empty.
    """
    sentences = {tuple(s) for s in valid}
    if not sentences:
        raise AgentError("the task's valid language is empty")
    probabilities = [sentence_probability(model, s) for s in sentences]
    precision = float(min(1.0, sum(probabilities)))
    recall = sum(p > 0.0 for p in probabilities) / len(sentences)
    support = bounded_support(model, max(len(s) for s in sentences), max_prefixes)
    if support is None:
        return LanguageScore(precision, recall, None, None, "exact")
    support_precision = len(sentences & support) / len(support) if support else 0.0
    return LanguageScore(precision, recall, support_precision, len(support), "exact")


def bounded_support(
    model: SentenceModel, max_length: int, max_prefixes: int = SUPPORT_PREFIXES
) -> set[tuple[str, ...]] | None:
    """Every sentence the model generates with positive probability, if all have at most
    ``max_length`` primitives and the walk over their prefixes visits at most ``max_prefixes``;
    None when a longer prefix has positive probability (the language then holds longer
    sentences, perhaps infinitely many) or the cap is reached."""
    sentences: set[tuple[str, ...]] = set()
    stack: list[tuple[int, ...]] = [()]
    visited = 0
    while stack:
        prefix = stack.pop()
        visited += 1
        if visited > max_prefixes or len(prefix) > max_length:
            return None
        probs, end = model.distribution(prefix)
        if end > 0.0 and prefix:
            sentences.add(tuple(model.primitive_names[a] for a in prefix))
        stack.extend(prefix + (int(a),) for a in np.flatnonzero(probs))
    return sentences


def score_rollouts(
    sequences: Sequence[tuple[str, ...]],
    successes: Sequence[bool],
    valid: Collection[tuple[str, ...]],
) -> LanguageScore:
    """Precision and recall of an agent's language estimated from rollouts.

    An episode's sequence counts as valid when it is a valid sentence, or when the env ended it
    with success and it is a prefix of one (an env may end at success before a sentence's
    trailing primitives: the toolbox stops at the eighth hand-over, before the last ``home``);
    it then covers those sentences (:func:`agents.evaluation.covered_sentences`).

    Raises:
        AgentError: no rollouts, or ``valid`` is empty.
    """
    sentences = {tuple(s) for s in valid}
    if not sequences or not sentences:
        raise AgentError("scoring rollouts needs at least one episode and a valid language")
    covered: set[tuple[str, ...]] = set()
    n_valid = 0
    for sequence, success in zip(sequences, successes, strict=True):
        if sequence in sentences:
            hits = {sequence}
        else:
            hits = covered_sentences([sequence], sentences) if success else set()
        n_valid += bool(hits)
        covered |= hits
    return LanguageScore(
        n_valid / len(sequences),
        len(covered) / len(sentences),
        None,
        None,
        f"rollouts ({len(sequences)} episodes)",
    )
