"""The ``alergia`` baseline: ALERGIA's probabilistic automaton of the demonstrations, as a policy.

ALERGIA (Carrasco & Oncina, 1994) learns a deterministic probabilistic finite automaton by state
merging: it builds the frequency prefix tree of the demonstrations, then, in order of their
prefixes (shortest first, then lexicographic), merges each state into the first earlier kept
state whose outgoing frequencies do not differ significantly (a Hoeffding bound at level
``eps``), recursively for their common futures. The implementation is AALpy's (``run_Alergia``),
a real dependency; this module feeds it the demonstrations and converts what it learns into an
:class:`agents.automaton.ProbabilisticAutomaton`, which the agent uses, saves and loads.

How the data are put to AALpy, read from its source (``aalpy/learning_algs/stochastic_passive``,
2.0):

- ``automaton_type="mc"`` (a Markov chain with labelled states), not ``"smm"``: a stochastic
  Mealy machine models outputs *given inputs* (``[I, O, I, O, ...]``) and a demonstration has no
  inputs, only the primitives it emits. In an MC every sequence starts with the same initial
  output (here ``<start>``), each later symbol labels the state it leads to, merged states must
  carry the same label, and the successors of a state are keyed by their labels, so the result
  is deterministic: one state per (state, primitive).
- The end of a demonstration is an explicit symbol ``<end>`` appended to it. AALpy's MC has no
  stopping probability of its own (a state's probabilities are its outgoing frequencies,
  normalised), and it merges a leaf (a state no sequence continues from) with any state of the
  same label, so without the marker a demonstration's end would be lost in every merge. With
  it, ``P(end | state)`` is the merged frequency of ``<end>`` after that state over all its
  outgoing frequencies, and the end frequency takes part in the compatibility test, as in the
  original ALERGIA's ``f(q, #)``. The ``<end>`` states (all merged into one) are dropped in the
  conversion: their incoming probability is the state's end probability.
- The symbols are primitive names (``<start>`` and ``<end>`` are refused as primitive names),
  so the automaton does not depend on the env's action order.

Since merged states carry the same label, every automaton it returns refines the bigram chain
(``ngram``): each state is reached by one primitive, its transitions are bigrams of the
demonstrations, so its language lies within the bigram's; when the test rejects no merge, all
states of one label merge and the automaton *is* the bigram chain, probabilities included (the
merged counts are the bigram counts). AALpy tests compatibility on the prefix tree's *original*
frequencies (not the merged ones) and always merges a leaf, and its Hoeffding bound
``(1/sqrt(n1) + 1/sqrt(n2)) sqrt(ln(2/eps) / 2)`` exceeds 1, the largest difference two relative
frequencies can show, unless ``1/sqrt(n1) + 1/sqrt(n2) < 0.74`` at the default ``eps`` (never
when a state was visited once; two states visited equally often, not before 8 visits each). So
with few demonstrations it merges freely: one demonstration with no repeated primitive gives
back exactly that demonstration with probability 1, but one that repeats a primitive
(``a b a``) merges the two ``a`` states into a loop (``a (b a)*``).

Determinism: AALpy uses no randomness, orders its states by prefix, and its only unordered
iterations (sets in the compatibility test) compute an all-of whose result does not depend on
the order; the counts in a merge are sums of integers. So the automaton depends on the
demonstrations as a multiset only: not on their order, nor on ``PYTHONHASHSEED`` (tested).

Its language: that of the automaton, exactly (``language(max_length)``, and
:func:`agents.language.score_model_language`); infinite when a merge made a loop. Masks and the
fallback are those of every :class:`agents.sequence_policy.SequencePolicy`. Saved as
``automaton.json`` (:mod:`agents.automaton`) and ``agent.json`` (kind, primitive names, masks,
``eps``); loading reads the automaton and does not run AALpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar, Self

import gymnasium as gym
import numpy as np

from agents.automaton import (
    AutomatonModel,
    AutomatonState,
    ProbabilisticAutomaton,
    read_automaton,
    write_automaton,
)
from agents.demonstration_policy import build_saved, demonstration_indices
from agents.errors import AgentError
from agents.registry import BuildRequest, BuiltAgent
from agents.saved import entry, member_path, read_metadata, write_metadata
from agents.sequence_policy import SequencePolicy

START = "<start>"
END = "<end>"
DEFAULT_EPS = 0.05
"""AALpy's default ``eps`` of ``run_Alergia``: the Hoeffding test's significance level."""


def check_eps(eps: Any) -> float:
    """``eps`` as a float if it is a number in (0, 2] (AALpy's range; larger merges less).

    Raises:
        AgentError: anything else.
    """
    if (
        isinstance(eps, bool)
        or not isinstance(eps, int | float)
        or not math.isfinite(eps)
        or not 0.0 < eps <= 2.0
    ):
        raise AgentError(f"ALERGIA's eps must be a number in (0, 2], got {eps!r}")
    return float(eps)


def learn_automaton(
    demonstrations: Sequence[Sequence[str]],
    primitive_names: Sequence[str],
    eps: float = DEFAULT_EPS,
) -> ProbabilisticAutomaton:
    """ALERGIA's automaton of ``demonstrations`` (AALpy's ``run_Alergia``; module docstring).

    Args:
        demonstrations: primitive-name sequences.
        primitive_names: the env's primitives (the demonstrations' must be among them).
        eps: the Hoeffding test's significance level, in (0, 2].

    Raises:
        AgentError: see :func:`agents.demonstration_policy.demonstration_indices`; a primitive
            named ``<start>`` or ``<end>``; a bad ``eps``; demonstrations too long for AALpy's
            recursion.
    """
    from aalpy.learning_algs import run_Alergia

    eps = check_eps(eps)
    reserved = sorted({START, END} & set(primitive_names))
    if reserved:
        raise AgentError(f"a primitive may not be named {reserved[0]!r} (ALERGIA's marker)")
    demonstration_indices(demonstrations, primitive_names)  # the errors a user should see
    data = [[START, *demo, END] for demo in demonstrations]
    try:
        chain = run_Alergia(data, automaton_type="mc", eps=eps)
    except RecursionError:
        longest = max(len(demo) for demo in demonstrations)
        raise AgentError(
            f"AALpy's ALERGIA recurses deeper than Python allows on demonstrations of up to "
            f"{longest} primitives: shorten them"
        ) from None
    return automaton_of_chain(chain)


def automaton_of_chain(chain: Any) -> ProbabilisticAutomaton:
    """The automaton of AALpy's ``MarkovChain`` learned from ``<start> ... <end>`` data: its
    initial state first, then its other states in AALpy's order (by prefix), the ``<end>``
    states dropped and their incoming probability turned into end probabilities."""
    initial = chain.initial_state
    kept = [initial] + [s for s in chain.states if s is not initial and s.output != END]
    number = {id(state): i for i, state in enumerate(kept)}
    states = []
    for state in kept:
        end = 0.0
        transitions = []
        for target, prob in state.transitions:
            if target.output == END:
                end += float(prob)
            else:
                transitions.append((str(target.output), number[id(target)], float(prob)))
        states.append(AutomatonState(tuple(sorted(transitions)), end))
    return ProbabilisticAutomaton(tuple(states))


class AlergiaAgent(SequencePolicy):
    """A sequence policy over a probabilistic automaton (learned by :meth:`learn`).

    Args:
        automaton: the automaton; the primitives it emits must be in ``primitive_names``.
        primitive_names: the env's primitives in action-index order.
        use_masks: restrict choices to the ``action_masks`` passed to ``predict``.
        rng: the source of randomness for sampling; a fresh unseeded one if None.
        kind: the agent kind it is saved as; ``alergia`` if None.
        eps: the significance level the automaton was learned with (kept in ``agent.json``).

    Raises:
        AgentError: a bad ``eps``, or see :class:`agents.automaton.AutomatonModel`.
    """

    default_kind: ClassVar[str] = "alergia"
    format_name: ClassVar[str] = "mpgrammar.alergia_agent"
    format_version: ClassVar[int] = 1
    model: AutomatonModel

    def __init__(
        self,
        automaton: ProbabilisticAutomaton,
        primitive_names: Sequence[str],
        use_masks: bool = True,
        rng: np.random.Generator | None = None,
        kind: str | None = None,
        eps: float = DEFAULT_EPS,
    ) -> None:
        self.eps = check_eps(eps)
        self.kind = self.default_kind if kind is None else kind
        self.automaton = automaton
        super().__init__(AutomatonModel(automaton, primitive_names), use_masks, rng)

    @classmethod
    def learn(
        cls,
        demonstrations: Sequence[Sequence[str]],
        primitive_names: Sequence[str],
        use_masks: bool = True,
        rng: np.random.Generator | None = None,
        kind: str | None = None,
        eps: float = DEFAULT_EPS,
    ) -> Self:
        """The agent of ALERGIA's automaton of ``demonstrations`` (:func:`learn_automaton`)."""
        automaton = learn_automaton(demonstrations, primitive_names, eps)
        return cls(automaton, primitive_names, use_masks, rng, kind, eps)

    def save(self, path: str | Path) -> None:
        """Write ``path/automaton.json`` and ``path/agent.json`` (directory created)."""
        directory = Path(path)
        directory.mkdir(parents=True, exist_ok=True)
        write_automaton(self.automaton, directory / "automaton.json")
        write_metadata(
            directory,
            self.format_name,
            self.format_version,
            self.kind,
            automaton="automaton.json",
            primitive_names=list(self.primitive_names),
            use_masks=self.use_masks,
            eps=self.eps,
        )

    @classmethod
    def load(cls, path: str | Path, rng: np.random.Generator | None = None) -> Self:
        """Read an agent written by :meth:`save` (AALpy is not run).

        Raises:
            AgentError: naming the file: ``agent.json`` missing, of another format, or with an
                entry of the wrong type; the automaton missing, outside the directory, too
                large, malformed, or emitting a primitive not in ``primitive_names``.
        """
        directory = Path(path)
        meta = read_metadata(directory, "ALERGIA agent", cls.format_name, cls.format_version)
        names = entry(meta, "primitive_names", list, directory)
        if not all(isinstance(name, str) for name in names):
            raise AgentError(f"{directory / 'agent.json'}: primitive_names must all be strings")
        eps = entry(meta, "eps", (int, float), directory)
        use_masks = entry(meta, "use_masks", bool, directory)
        kind = entry(meta, "agent", str, directory)
        automaton_path = member_path(meta, "automaton", directory)
        automaton = read_automaton(automaton_path)
        try:
            return cls(automaton, names, use_masks, rng, kind, eps)
        except AgentError as error:
            raise AgentError(f"{directory / 'agent.json'}: {error}") from None


def build_alergia(
    demonstrations: Sequence[Sequence[str]], env: gym.Env, seed: int, **options: Any
) -> AlergiaAgent:
    """The ALERGIA agent of ``demonstrations`` for ``env`` (its ``unwrapped.primitive_names``),
    sampling seeded by ``seed``; ``options``: ``use_masks``, ``eps``."""
    names = env.unwrapped.primitive_names  # type: ignore[attr-defined]
    return AlergiaAgent.learn(demonstrations, names, rng=np.random.default_rng(seed), **options)


def build(request: BuildRequest) -> BuiltAgent:
    """The ``alergia`` kind's ``build(request) -> BuiltAgent`` (``agents.registry``): ALERGIA
    on ``request.demonstrations`` at AALpy's default ``eps``, saved in
    ``request.out_dir/agent``; its cost is the demonstrations and the learning's seconds."""
    return build_saved(request, AlergiaAgent.learn)


def load(path: Path, rng: np.random.Generator | None = None) -> AlergiaAgent:
    """The ``alergia`` kind's loader (``agents.registry``)."""
    return AlergiaAgent.load(path, rng)
