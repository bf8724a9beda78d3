"""A deterministic probabilistic finite automaton over primitives: a sentence model and its file.

The automaton (DPFA) has states numbered from 0, the initial state. Each state gives every
primitive it may emit a probability and the state that emitting it leads to (at most one state
per primitive: the automaton is deterministic), and gives the sentence a probability of ending
there; a state's probabilities sum to 1. A sentence's probability is the product of the
probabilities along its one path from state 0, times the end probability of the state it stops
in, so the automaton is a :class:`agents.sequence_policy.SentenceModel`
(:class:`AutomatonModel`): after a prefix, the next primitive's probabilities and the end
probability are those of the state the prefix leads to, and a prefix the automaton cannot
follow (a primitive its state does not emit) has no mass at all. ALERGIA (``agents/alergia.py``)
learns such an automaton; this module knows nothing of how.

The file (``automaton.json``, standard JSON, written atomically)::

    {"format": "mpgrammar.automaton", "version": 1,
     "states": [{"end": 0.0, "next": {"pick_far": [1, 0.25], "pick_near": [1, 0.75]}},
                {"end": 1.0, "next": {}}]}

``next`` maps a primitive to ``[target state, probability]``. Reading trusts nothing: the file is
within ``MPGRAMMAR_MAX_FILE_BYTES`` and the JSON limits (:mod:`mpgrammar.files`), and every
state, target and probability is checked for its type and range before the model is built.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.errors import AgentError
from agents.sequence_policy import SentenceModel
from mpgrammar.files import parse_json, read_bytes, write_text_atomic

FORMAT = "mpgrammar.automaton"
FORMAT_VERSION = 1
SUM_TOLERANCE = 1e-9
"""How far from 1 a state's probabilities may sum (they are ratios of counts, in floats)."""


@dataclass(frozen=True, slots=True)
class AutomatonState:
    """One state of a :class:`ProbabilisticAutomaton`.

    Attributes:
        transitions: ``(primitive, target state, probability)``, sorted by primitive, one per
            primitive the state emits.
        end: the probability that the sentence ends in this state.
    """

    transitions: tuple[tuple[str, int, float], ...]
    end: float


@dataclass(frozen=True, slots=True)
class ProbabilisticAutomaton:
    """A deterministic probabilistic finite automaton over primitive names (module docstring).

    Attributes:
        states: state 0 is the initial state.

    Raises:
        AgentError: no state, a target that is no state, a primitive emitted twice by one
            state, a probability outside [0, 1], or a state whose probabilities do not sum
            to 1 (naming the state).
    """

    states: tuple[AutomatonState, ...]

    def __post_init__(self) -> None:
        if not self.states:
            raise AgentError("the automaton has no state")
        for number, state in enumerate(self.states):
            symbols = [symbol for symbol, _, _ in state.transitions]
            if len(set(symbols)) != len(symbols):
                raise AgentError(f"state {number} emits a primitive twice")
            probabilities = [state.end] + [prob for _, _, prob in state.transitions]
            if not all(0.0 <= prob <= 1.0 for prob in probabilities):
                raise AgentError(f"state {number}: a probability outside [0, 1]")
            if abs(math.fsum(probabilities) - 1.0) > SUM_TOLERANCE:
                total = math.fsum(probabilities)
                raise AgentError(f"state {number}: probabilities sum to {total:.12g}, not 1")
            for symbol, target, _ in state.transitions:
                if not 0 <= target < len(self.states):
                    raise AgentError(
                        f"state {number}: {symbol!r} goes to state {target}, "
                        f"but there are {len(self.states)} states"
                    )

    @property
    def symbols(self) -> frozenset[str]:
        """Every primitive some state emits."""
        return frozenset(symbol for state in self.states for symbol, _, _ in state.transitions)

    def to_json(self) -> dict[str, Any]:
        """The file's document (module docstring)."""
        return {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "states": [
                {
                    "end": state.end,
                    "next": {symbol: [target, prob] for symbol, target, prob in state.transitions},
                }
                for state in self.states
            ],
        }


def write_automaton(automaton: ProbabilisticAutomaton, path: str | Path) -> None:
    """Write ``automaton`` to ``path`` as JSON, atomically."""
    text = json.dumps(automaton.to_json(), indent=1) + "\n"
    write_text_atomic(path, text, AgentError, "automaton")


def read_automaton(path: str | Path) -> ProbabilisticAutomaton:
    """The automaton written by :func:`write_automaton` to ``path``.

    Raises:
        AgentError: naming the file (and the state): unreadable, not JSON, another format, an
            entry of the wrong type, or an automaton that breaks the rules of
            :class:`ProbabilisticAutomaton`.
        LimitError: the file is larger than ``MPGRAMMAR_MAX_FILE_BYTES`` or nested too deep.
    """
    source = str(path)
    data = read_bytes(path, "automaton", AgentError)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise AgentError(f"{source}: cannot read automaton (not UTF-8 text)") from None
    document = parse_json(text, source, AgentError)
    if (
        not isinstance(document, dict)
        or document.get("format") != FORMAT
        or document.get("version") != FORMAT_VERSION
        or isinstance(document.get("version"), bool)
    ):
        raise AgentError(f"{source}: not a {FORMAT} v{FORMAT_VERSION} file")
    states = document.get("states")
    if not isinstance(states, list):
        raise AgentError(f"{source}: 'states' must be a list of states")
    try:
        return ProbabilisticAutomaton(
            tuple(_state(value, number) for number, value in enumerate(states))
        )
    except AgentError as error:
        raise AgentError(f"{source}: {error}") from None


def _probability(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _state(value: Any, number: int) -> AutomatonState:
    """One state of the file, checked for its types."""
    if not isinstance(value, dict) or set(value) != {"end", "next"}:
        raise AgentError(f"state {number} must be an object with 'end' and 'next' only")
    end, nexts = value["end"], value["next"]
    if not _probability(end):
        raise AgentError(f"state {number}: 'end' must be a number, got {end!r}")
    if not isinstance(nexts, dict):
        raise AgentError(f"state {number}: 'next' must be an object")
    transitions = []
    for symbol, pair in sorted(nexts.items()):
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or not isinstance(pair[0], int)
            or isinstance(pair[0], bool)
            or not _probability(pair[1])
        ):
            raise AgentError(
                f"state {number}: {symbol!r} must map to [target state, probability], got {pair!r}"
            )
        transitions.append((symbol, pair[0], float(pair[1])))
    return AutomatonState(tuple(transitions), float(end))


class AutomatonModel(SentenceModel):
    """The automaton's next-primitive distribution, indexed like the env's actions.

    Args:
        automaton: the automaton; every primitive it emits must be one of ``primitive_names``.
        primitive_names: the env's primitives in action-index order.

    Raises:
        AgentError: the automaton emits a primitive the env does not have.
    """

    def __init__(self, automaton: ProbabilisticAutomaton, primitive_names: Sequence[str]) -> None:
        super().__init__(primitive_names)
        index = {name: i for i, name in enumerate(self.primitive_names)}
        unknown = sorted(automaton.symbols - set(index))
        if unknown:
            raise AgentError(
                f"automaton primitive {unknown[0]!r} is not a primitive of the env "
                f"(primitives: {', '.join(self.primitive_names)})"
            )
        self.automaton = automaton
        #: per state: action index -> next state; the next-primitive probabilities; the end's
        self._targets: list[dict[int, int]] = []
        self._probs: list[NDArray[np.float64]] = []
        self._ends: list[float] = []
        for state in automaton.states:
            probs = np.zeros(self.n_actions)
            targets = {}
            for symbol, target, prob in state.transitions:
                probs[index[symbol]] = prob
                targets[index[symbol]] = target
            self._targets.append(targets)
            self._probs.append(probs)
            self._ends.append(state.end)

    def state_after(self, sentence: Sequence[int]) -> int | None:
        """The state ``sentence`` leads to from state 0, or None if the automaton cannot follow
        it (a primitive its state does not emit, or one of probability 0)."""
        state = 0
        for action in sentence:
            target = self._targets[state].get(int(action))
            if target is None or self._probs[state][int(action)] <= 0.0:
                return None
            state = target
        return state

    def distribution(self, sentence: Sequence[int]) -> tuple[NDArray[np.float64], float]:
        state = self.state_after(sentence)
        if state is None:
            return np.zeros(self.n_actions), 0.0
        return self._probs[state].copy(), self._ends[state]
