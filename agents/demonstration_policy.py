"""Memorising baselines: next-primitive counts over the demonstrations, as sequence policies.

:class:`PrefixCountModel` counts, in the demonstrations padded with a start and an end symbol,
which primitive (or the end) follows each *context*, and predicts in proportion to those counts
(maximum likelihood, no smoothing: an unseen continuation has probability 0). The context of a
sentence is either all of it (``context_length=None``: a prefix tree of the demonstrations,
the ``replay`` agent) or its last ``n - 1`` symbols, start symbols included (an order-``n``
Markov chain, the ``ngram`` agent).

:class:`DemonstrationPolicy` is a :class:`agents.sequence_policy.SequencePolicy` over such a
model, so the masks, the fallback (uniform over the mask when no counted continuation is
feasible, then a new sentence) and the language are those of every sequence policy. It keeps
its demonstrations and saves them: a directory with ``demonstrations.demos`` (the DEMOS text
format) and ``agent.json`` (kind, primitive names, masks, options); loading rebuilds the counts.

:func:`build_saved` is the registry's ``build`` of every agent fitted from the demonstrations
alone in milliseconds (these and ``alergia``): the agent of the request's demonstrations with
its kind's ``options``, saved.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar, Protocol, Self

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from agents.errors import AgentError
from agents.registry import BuildRequest, BuiltAgent, get_agent_kind
from agents.saved import entry, member_path, read_metadata, write_atomically, write_metadata
from agents.sequence_policy import SentenceModel, SequencePolicy
from grammar.demos import format_demos, read_demos
from grammar.errors import GrammarError

START = -1  # the start symbol in a context (never an action index)


def demonstration_indices(
    demonstrations: Sequence[Sequence[str]], primitive_names: Sequence[str]
) -> list[tuple[int, ...]]:
    """The demonstrations as action indices.

    Raises:
        AgentError: no demonstrations, an empty one, or a primitive the env does not have
            (naming the demonstration, 1-based, and the primitive).
    """
    index = {name: i for i, name in enumerate(primitive_names)}
    if not demonstrations:
        raise AgentError("no demonstrations to build the agent from")
    sequences = []
    for number, demo in enumerate(demonstrations, start=1):
        if not demo:
            raise AgentError(f"demonstration {number} is empty")
        unknown = [name for name in demo if name not in index]
        if unknown:
            raise AgentError(
                f"demonstration {number}: unknown primitive {unknown[0]!r} "
                f"(primitives: {', '.join(primitive_names)})"
            )
        sequences.append(tuple(index[name] for name in demo))
    return sequences


class PrefixCountModel(SentenceModel):
    """Next-primitive counts after each context of the demonstrations (see module docstring).

    Args:
        demonstrations: primitive-name sequences.
        primitive_names: the env's primitives in action-index order.
        context_length: the context is the sentence's last ``context_length`` symbols
            (``n - 1`` for an order-``n`` chain, start-padded), or the whole sentence for None.

    Raises:
        AgentError: see :func:`demonstration_indices`; a negative ``context_length``.
    """

    def __init__(
        self,
        demonstrations: Sequence[Sequence[str]],
        primitive_names: Sequence[str],
        context_length: int | None,
    ) -> None:
        super().__init__(primitive_names)
        if context_length is not None and context_length < 0:
            raise AgentError(f"context length must be >= 0, got {context_length}")
        self.context_length = context_length
        #: context -> how often each primitive ``(n_actions,)`` and the end followed it
        self.next_counts: dict[tuple[int, ...], NDArray[np.float64]] = {}
        self.end_counts: dict[tuple[int, ...], int] = {}
        for demo in demonstration_indices(demonstrations, primitive_names):
            for k in range(len(demo)):
                key = self.context(demo[:k])
                self.next_counts.setdefault(key, np.zeros(self.n_actions))[demo[k]] += 1.0
            key = self.context(demo)
            self.end_counts[key] = self.end_counts.get(key, 0) + 1

    def context(self, sentence: Sequence[int]) -> tuple[int, ...]:
        """What the model conditions on after ``sentence``."""
        if self.context_length is None:
            return tuple(int(a) for a in sentence)
        if self.context_length == 0:
            return ()
        padded = (START,) * self.context_length + tuple(int(a) for a in sentence)
        return padded[-self.context_length :]

    def distribution(self, sentence: Sequence[int]) -> tuple[NDArray[np.float64], float]:
        key = self.context(sentence)
        nexts = self.next_counts.get(key, np.zeros(self.n_actions))
        end = self.end_counts.get(key, 0)
        total = nexts.sum() + end
        if total <= 0.0:
            return np.zeros(self.n_actions), 0.0
        return nexts / total, end / total


class SavedAgent(Protocol):
    """What :func:`build_saved` needs of the agent it builds."""

    def save(self, path: str | Path) -> None: ...


def build_saved(request: BuildRequest, make: Callable[..., SavedAgent]) -> BuiltAgent:
    """A registry ``build``: ``make(demonstrations, primitive_names, rng=..., kind=...,
    **options)``, saved in ``request.out_dir/agent``.

    ``options`` are those of the request's kind in ``agents.registry`` (the n-gram kinds'
    order), ``rng`` is seeded by ``request.seed``, and ``kind`` is the request's, so that the
    saved agent names the kind that built it. It takes no env step; its cost is the
    demonstrations and the seconds of fitting.

    Raises:
        AgentError: ``request.kind`` is not a kind, or what ``make`` raises.
    """
    options = dict(get_agent_kind(request.kind).options)
    started = time.perf_counter()
    rng = np.random.default_rng(request.seed)
    agent = make(
        request.demonstrations, request.primitive_names, rng=rng, kind=request.kind, **options
    )
    agent.save(request.out_dir / "agent")
    return BuiltAgent(
        agent,
        demonstrations=len(request.demonstrations),
        wall_clock_s=time.perf_counter() - started,
    )


class DemonstrationPolicy(SequencePolicy):
    """A sequence policy over the counts of its demonstrations; subclasses set the context.

    Args:
        demonstrations: primitive-name sequences.
        primitive_names: the env's primitives in action-index order.
        use_masks: restrict choices to the ``action_masks`` passed to ``predict``.
        rng: the source of randomness for sampling; a fresh unseeded one if None.
        kind: the agent kind it is saved as (``agents.registry``); the class's
            ``default_kind`` if None.
    """

    default_kind: ClassVar[str] = ""
    format_name: ClassVar[str] = ""
    format_version: ClassVar[int] = 1
    #: constructor keywords besides demonstrations, names, masks and rng; saved in agent.json
    option_names: ClassVar[tuple[str, ...]] = ()
    model: PrefixCountModel

    def __init__(
        self,
        demonstrations: Sequence[Sequence[str]],
        primitive_names: Sequence[str],
        use_masks: bool = True,
        rng: np.random.Generator | None = None,
        kind: str | None = None,
    ) -> None:
        self.kind = self.default_kind if kind is None else kind
        self.demonstrations = tuple(tuple(demo) for demo in demonstrations)
        model = PrefixCountModel(self.demonstrations, primitive_names, self.context_length())
        super().__init__(model, use_masks, rng)

    def context_length(self) -> int | None:
        """The model's context length (see :class:`PrefixCountModel`)."""
        raise NotImplementedError

    @classmethod
    def build(
        cls, demonstrations: Sequence[Sequence[str]], env: gym.Env, seed: int, **options: Any
    ) -> Self:
        """An agent for ``env`` (only its ``unwrapped.primitive_names`` are read).

        Args:
            demonstrations: primitive-name sequences.
            env: the env the agent will act in.
            seed: seeds the agent's sampling.
            options: the constructor's keywords (``use_masks``, and the subclass's options).
        """
        names = env.unwrapped.primitive_names  # type: ignore[attr-defined]
        return cls(demonstrations, names, rng=np.random.default_rng(seed), **options)

    @classmethod
    def build_for(cls, request: BuildRequest) -> BuiltAgent:
        """The kind's ``build`` for ``agents.registry``: the agent of ``request.demonstrations``
        over ``request.primitive_names`` with its kind's options (:func:`build_saved`)."""
        return build_saved(request, cls)

    def save(self, path: str | Path) -> None:
        """Write ``path/demonstrations.demos`` and ``path/agent.json`` (directory created)."""
        directory = Path(path)
        directory.mkdir(parents=True, exist_ok=True)
        write_atomically(directory / "demonstrations.demos", format_demos(self.demonstrations))
        write_metadata(
            directory,
            self.format_name,
            self.format_version,
            self.kind,
            demonstrations="demonstrations.demos",
            primitive_names=list(self.primitive_names),
            use_masks=self.use_masks,
            **{name: getattr(self, name) for name in self.option_names},
        )

    @classmethod
    def load(cls, path: str | Path, rng: np.random.Generator | None = None) -> Self:
        """Read an agent written by :meth:`save`.

        Raises:
            AgentError: ``path/agent.json`` missing or of another kind, the demonstrations
                missing, too large or malformed.
        """
        directory = Path(path)
        what = f"{cls.default_kind} agent"
        meta = read_metadata(directory, what, cls.format_name, cls.format_version)
        missing = [
            key
            for key in ("demonstrations", "primitive_names", "use_masks", *cls.option_names)
            if key not in meta
        ]
        if missing:
            raise AgentError(f"{directory / 'agent.json'}: no {missing[0]!r} entry")
        demos_path = member_path(meta, "demonstrations", directory)
        try:
            demonstrations = read_demos(demos_path)
        except GrammarError as error:
            raise AgentError(str(error)) from None
        options = {name: meta[name] for name in cls.option_names}
        kind = entry(meta, "agent", str, directory)
        names = meta["primitive_names"]
        return cls(demonstrations, names, bool(meta["use_masks"]), rng, kind=kind, **options)
