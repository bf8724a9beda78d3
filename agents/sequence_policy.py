"""Policies whose next primitive depends only on the primitives of the current sentence.

The PCFG, beam-search grammar, replay and n-gram agents all choose the next primitive from a
distribution over the env's actions given the primitives executed so far, and all treat that
distribution the same way. This module holds what they share:

- :class:`SentenceModel`: the distribution ``P(next primitive | sentence)`` and
  ``P(sentence ends | sentence)`` over action indices; subclasses implement
  :meth:`SentenceModel.distribution`. :meth:`SentenceModel.continuation` drops ``<end>`` (the
  env, not the model, ends episodes) and begins a new sentence when the current one is
  complete; :meth:`SentenceModel.language` enumerates the sentences the model generates.
- :class:`SequencePolicy`: the SB3-like ``predict`` over such a model, with the episode's
  history carried through ``state`` (one :class:`SequenceState` per env, reset by
  ``episode_start``), masks, and the fallback when nothing of the model's support is feasible
  (a uniform choice over the mask, counted in ``state.fallback_steps``, after which a new
  sentence begins: the agent re-plans from the start, so a failed attempt can be retried).
  A masked primitive is never chosen.

The language. ``language(max_length)`` gives every sentence of at most ``max_length``
primitives that the model generates from a fresh start with positive probability, with its
probability ``prod_i P(s_i | s_<i) * P(<end> | s)`` (exact: a depth-first walk over the
prefixes with positive probability). The probabilities sum to 1 minus the mass of longer
sentences (and of the empty sentence, which only a unigram model generates and no policy
executes). A walk that visits more than ``max_prefixes`` prefixes raises rather than
truncating silently.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.errors import AgentError

MAX_PREFIXES = 1_000_000
Language = dict[tuple[str, ...], float]
"""Sentences (primitive names) -> probability."""


class SentenceModel(ABC):
    """A distribution of the next primitive given the current sentence, over action indices.

    Args:
        primitive_names: the env's primitives in action-index order.
    """

    def __init__(self, primitive_names: Sequence[str]) -> None:
        self.primitive_names = tuple(primitive_names)

    @property
    def n_actions(self) -> int:
        return len(self.primitive_names)

    @abstractmethod
    def distribution(self, sentence: Sequence[int]) -> tuple[NDArray[np.float64], float]:
        """The next primitive's probabilities and the probability that the sentence ends.

        Args:
            sentence: the action indices of the sentence so far.

        Returns:
            ``(next_probs, end_prob)``: ``next_probs`` is ``(n_actions,)``; together with
            ``end_prob`` it sums to 1, or everything is 0 when the model never generates
            ``sentence`` (as a prefix).
        """

    def support(self, sentence: Sequence[int]) -> NDArray[np.bool_]:
        """``(n_actions,)`` bool: the primitives with positive probability after ``sentence``."""
        return self.distribution(sentence)[0] > 0.0

    def continuation(self, sentence: Sequence[int]) -> tuple[tuple[int, ...], NDArray[np.float64]]:
        """The sentence the next primitive extends, and that primitive's probabilities.

        The env decides when an episode ends, so ``<end>`` is never an action: its mass is
        dropped and the primitives' probabilities renormalised. When the model puts all its
        mass on ``<end>`` (the sentence is complete but the episode goes on), the next primitive
        begins a new sentence.

        Args:
            sentence: the action indices of the current sentence.

        Returns:
            ``(base, probs)``: ``base`` is ``sentence`` or ``()`` when a new sentence begins;
            ``probs`` is ``(n_actions,)``, summing to 1, or all 0 when the model never generates
            ``sentence``.
        """
        base = tuple(int(a) for a in sentence)
        probs, end = self.distribution(base)
        if probs.sum() <= 0.0 and end > 0.0:
            base = ()
            probs, _ = self.distribution(base)
        total = probs.sum()
        return base, (probs / total if total > 0.0 else probs)

    def language(self, max_length: int, max_prefixes: int = MAX_PREFIXES) -> Language:
        """Every sentence of at most ``max_length`` primitives, with its probability.

        See the module docstring; the walk is exact, the mass of longer sentences is left out.

        Raises:
            AgentError: the walk would visit more than ``max_prefixes`` prefixes.
        """
        sentences: Language = {}
        stack: list[tuple[tuple[int, ...], float]] = [((), 1.0)]
        visited = 0
        while stack:
            prefix, prob = stack.pop()
            visited += 1
            if visited > max_prefixes:
                raise AgentError(
                    f"the language's prefixes of at most {max_length} primitives number more "
                    f"than {max_prefixes}: lower max_length"
                )
            probs, end = self.distribution(prefix)
            if end > 0.0 and prefix:
                sentences[tuple(self.primitive_names[a] for a in prefix)] = prob * end
            if len(prefix) < max_length:
                stack.extend(
                    (prefix + (int(a),), prob * float(probs[a])) for a in np.flatnonzero(probs)
                )
        return sentences


@dataclass(frozen=True, slots=True)
class SequenceState:
    """One env's episode as a sequence policy sees it.

    Args:
        history: every primitive (action index) returned in this episode, in order.
        sentence: the primitives of the current sentence (a suffix of ``history``).
        fallback_steps: steps where the model offered no feasible primitive.
    """

    history: tuple[int, ...] = ()
    sentence: tuple[int, ...] = ()
    fallback_steps: int = 0


def fallback_mask(mask: NDArray[np.bool_] | None, n_actions: int) -> NDArray[np.bool_]:
    """The actions a fallback chooses among: the mask, or every action for no or an all-False
    mask (an env whose mask allows nothing has no feasible choice to respect)."""
    if mask is not None and mask.any():
        return mask
    return np.ones(n_actions, dtype=bool)


def batch_masks(action_masks: Any, n_envs: int) -> NDArray[np.bool_] | None:
    """``(n_envs, n_actions)`` bool masks from ``predict``'s ``action_masks``, or None."""
    if action_masks is None:
        return None
    return np.asarray(action_masks, dtype=bool).reshape(n_envs, -1)


def batch_starts(observation: Any, episode_start: Any) -> tuple[bool, int, NDArray[np.bool_]]:
    """``(batched, n_envs, starts)`` from ``predict``'s ``observation`` and ``episode_start``:
    ``observation`` is ``(obs_dim,)`` for one env or ``(n_envs, obs_dim)``."""
    obs = np.asarray(observation)
    batched = obs.ndim > 1
    n_envs = obs.shape[0] if batched else 1
    starts = (
        np.zeros(n_envs, dtype=bool)
        if episode_start is None
        else np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (n_envs,))
    )
    return batched, n_envs, starts


class SequencePolicy:
    """A :class:`SentenceModel` choosing the next primitive; SB3-like ``predict``.

    Args:
        model: the next-primitive model.
        use_masks: restrict choices to the ``action_masks`` passed to :meth:`predict`.
        rng: the source of randomness for sampling; a fresh unseeded one if None.
    """

    uses_masks: bool

    def __init__(
        self, model: SentenceModel, use_masks: bool = True, rng: np.random.Generator | None = None
    ) -> None:
        self.model = model
        self.primitive_names = model.primitive_names
        self.use_masks = use_masks
        self.uses_masks = use_masks
        self.rng = rng if rng is not None else np.random.default_rng()

    def fresh_state(self) -> SequenceState:
        """The state of an env at the start of an episode."""
        return SequenceState()

    def language(self, max_length: int, max_prefixes: int = MAX_PREFIXES) -> Language:
        """The sentences the policy's model generates (see :meth:`SentenceModel.language`)."""
        return self.model.language(max_length, max_prefixes)

    def action_distribution(
        self, sentence: Sequence[int], action_mask: NDArray[np.bool_] | None = None
    ) -> NDArray[np.float64]:
        """The closed-loop choice distribution after ``sentence``: ``(n_actions,)``, sums to 1.

        The model's next-primitive distribution (``<end>`` dropped), restricted to
        ``action_mask`` when given and renormalised; uniform over the mask when nothing of the
        model's support is left.
        """
        return self._choice(tuple(sentence), action_mask)[1]

    def _choice(
        self, sentence: tuple[int, ...], action_mask: NDArray[np.bool_] | None
    ) -> tuple[tuple[int, ...], NDArray[np.float64], bool]:
        base, probs = self.model.continuation(sentence)
        mask = None if action_mask is None else np.asarray(action_mask, dtype=bool)
        if mask is not None:
            if mask.shape != probs.shape:
                raise AgentError(
                    f"action mask has shape {mask.shape}, expected ({self.model.n_actions},)"
                )
            probs = np.where(mask, probs, 0.0)
        total = probs.sum()
        if total > 0.0:
            return base, probs / total, False
        allowed = fallback_mask(mask, len(probs))
        return base, allowed / allowed.sum(), True

    def predict(
        self,
        observation: Any,
        state: Sequence[SequenceState] | None = None,
        episode_start: Any = None,
        deterministic: bool = False,
        action_masks: Any = None,
    ) -> tuple[NDArray[np.int64], tuple[SequenceState, ...]]:
        """The next primitive for each env.

        Args:
            observation: ``(obs_dim,)`` for one env or ``(n_envs, obs_dim)``; only its batch
                size is used (the model conditions on the history, not on the observation).
            state: the state returned by the previous call, or None for fresh episodes.
            episode_start: ``(n_envs,)`` bool; True resets that env's history.
            deterministic: the most probable primitive (the lowest index on ties) instead of
                a sampled one.
            action_masks: ``(n_actions,)`` or ``(n_envs, n_actions)`` feasibility masks; used
                when ``uses_masks`` is set.

        Returns:
            ``(actions, state)``: actions ``()`` for one env or ``(n_envs,)``; the new state,
            one state per env.
        """
        batched, n_envs, starts = batch_starts(observation, episode_start)
        states = list(state) if state is not None else [self.fresh_state() for _ in range(n_envs)]
        if len(states) != n_envs:
            raise AgentError(f"state holds {len(states)} envs, the observation {n_envs}")
        masks = batch_masks(action_masks, n_envs) if self.uses_masks else None
        actions = np.zeros(n_envs, dtype=np.int64)
        for i in range(n_envs):
            current = self.fresh_state() if starts[i] else states[i]
            mask = None if masks is None else masks[i]
            actions[i], states[i] = self._step(current, mask, deterministic)
        return (actions if batched else actions.reshape(())), tuple(states)

    def _step(
        self, state: Any, mask: NDArray[np.bool_] | None, deterministic: bool
    ) -> tuple[int, Any]:
        """One env's closed-loop step: choose, and extend (or restart) the sentence."""
        base, probs, fallback = self._choice(state.sentence, mask)
        if deterministic:
            action = int(np.argmax(probs))
        else:
            action = int(self.rng.choice(len(probs), p=probs))
        return action, replace(
            state,
            history=state.history + (action,),
            sentence=() if fallback else base + (action,),
            fallback_steps=state.fallback_steps + int(fallback),
        )
