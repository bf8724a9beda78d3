"""The induced PCFG as a policy over an env's discrete primitives.

Each step the policy asks the grammar for the distribution of the next primitive given the
primitives executed so far in the episode (the parser's prefix probabilities), optionally keeps
only the primitives the env's ``action_masks()`` calls feasible, renormalises, and samples (or,
with ``deterministic=True``, takes the most probable primitive, the lowest index on ties).

History. ``predict`` follows SB3's recurrent-policy contract: the returned ``state`` carries,
per env, the primitives this policy returned since the episode began, and the caller passes it
back with ``episode_start`` set at the first step of every episode (as SB3's
``evaluate_policy`` does); ``state=None`` starts fresh histories. The policy assumes the env
executes the primitive it returned. The closed loop is :class:`agents.sequence_policy.
SequencePolicy` over the grammar's :class:`agents.next_primitive.NextPrimitiveModel`.

When the grammar offers nothing (documented choices):
- ``<end>`` is never an action: the env decides when the episode ends, so its mass is dropped
  and the primitives' probabilities renormalised. If ``<end>`` has all the mass mid-episode
  (the sentence is complete), the next primitive begins a new sentence from the start symbol.
- If no primitive with positive probability is feasible under the mask (a grasp slipped, say,
  and the grammar's ``give_*`` is infeasible), the policy falls back to a uniform choice among
  the feasible primitives, counts the step in ``state.fallback_steps``, and begins a new
  sentence after it (the grammar re-plans from its start symbol, so a failed turn can be
  retried). So a masked primitive is never chosen.

Open loop (``mode="open-loop"``): at the first step of an episode the policy samples a whole
sentence from the grammar (deterministic: the greedy sentence, the most probable next symbol,
``<end>`` included, at every step) and executes it primitive by primitive whatever happens;
masks are ignored, which is the point of the open-loop baseline. A finished plan is followed by
a new one.

Save format: a directory holding ``grammar.pcfg`` (the grammar text format) and ``agent.json``
(``agents.saved``), whose ``"agent"`` entry is the policy's ``kind`` (``pcfg``; ``beam`` for the
beam-search grammar of :mod:`agents.beam`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from agents.errors import AgentError
from agents.next_primitive import NextPrimitiveModel
from agents.registry import BuildRequest, BuiltAgent
from agents.saved import entry, member_path, read_metadata, write_metadata
from agents.sequence_policy import SequencePolicy, SequenceState
from grammar.model import Grammar
from grammar.sampling import sample
from grammar.text import parse_grammar, read_grammar, write_grammar

MODES = ("closed-loop", "open-loop")
FORMAT = "mpgrammar.pcfg_policy"
FORMAT_VERSION = 1
MAX_PLAN_LENGTH = 10_000


@dataclass(frozen=True, slots=True)
class PCFGState(SequenceState):
    """One env's episode as the policy sees it.

    Args:
        history: every primitive (action index) returned in this episode, in order.
        sentence: the primitives of the current sentence (a suffix of ``history``).
        fallback_steps: steps where the grammar offered no feasible primitive.
        plan: open loop only: the primitives of the sampled sentence still to execute.
    """

    plan: tuple[int, ...] = ()


class PCFGPolicy(SequencePolicy):
    """A PCFG choosing the next primitive; SB3-like ``predict``.

    Args:
        grammar: the (induced) grammar; its terminals must be names in ``primitive_names``.
        primitive_names: the env's primitives in action-index order
            (``env.unwrapped.primitive_names``).
        use_masks: restrict choices to the ``action_masks`` passed to :meth:`predict`.
        mode: ``"closed-loop"`` (re-plan every step) or ``"open-loop"`` (one sentence per reset).
        rng: the source of randomness for sampling; a fresh unseeded one if None.
        kind: the agent kind saved in ``agent.json`` (``pcfg``, or ``beam`` for the
            beam-search grammar).

    Raises:
        AgentError: unknown mode or a grammar terminal that is not a primitive.
    """

    model: NextPrimitiveModel

    def __init__(
        self,
        grammar: Grammar,
        primitive_names: Sequence[str],
        use_masks: bool = True,
        mode: str = "closed-loop",
        rng: np.random.Generator | None = None,
        kind: str = "pcfg",
    ) -> None:
        if mode not in MODES:
            raise AgentError(f"unknown PCFG policy mode {mode!r} (choose from {', '.join(MODES)})")
        super().__init__(NextPrimitiveModel(grammar, primitive_names), use_masks, rng)
        self.grammar = grammar
        self.mode = mode
        self.kind = kind
        self.uses_masks = use_masks and mode == "closed-loop"

    def fresh_state(self) -> PCFGState:
        return PCFGState()

    def _step(
        self, state: PCFGState, mask: NDArray[np.bool_] | None, deterministic: bool
    ) -> tuple[int, PCFGState]:
        if self.mode == "open-loop":
            return self._step_open_loop(state, deterministic)
        return super()._step(state, mask, deterministic)

    def _step_open_loop(self, state: PCFGState, deterministic: bool) -> tuple[int, PCFGState]:
        plan = state.plan or self.plan_sentence(deterministic)
        action = plan[0]
        return action, replace(
            state,
            history=state.history + (action,),
            sentence=state.sentence + (action,) if state.plan else (action,),
            plan=plan[1:],
        )

    def plan_sentence(self, deterministic: bool = False) -> tuple[int, ...]:
        """A whole sentence as action indices: sampled, or the greedy one."""
        index = {name: i for i, name in enumerate(self.primitive_names)}
        if not deterministic:
            return tuple(index[s] for s in sample(self.grammar, self.rng, MAX_PLAN_LENGTH))
        sentence: tuple[int, ...] = ()
        while len(sentence) < MAX_PLAN_LENGTH:
            probs, end = self.model.distribution(sentence)
            if end >= probs.max():
                return sentence
            sentence += (int(np.argmax(probs)),)
        raise AgentError(f"greedy sentence exceeds {MAX_PLAN_LENGTH} primitives")

    # -- persistence --------------------------------------------------------------------------

    def save(self, path: str | Path) -> None:
        """Write ``path/grammar.pcfg`` and ``path/agent.json`` (the directory is created)."""
        directory = Path(path)
        directory.mkdir(parents=True, exist_ok=True)
        write_grammar(self.grammar, directory / "grammar.pcfg")
        write_metadata(
            directory,
            FORMAT,
            FORMAT_VERSION,
            self.kind,
            grammar="grammar.pcfg",
            primitive_names=list(self.primitive_names),
            use_masks=self.use_masks,
            mode=self.mode,
        )

    @classmethod
    def load(cls, path: str | Path, rng: np.random.Generator | None = None) -> PCFGPolicy:
        """Read a policy written by :meth:`save`.

        Every entry of ``agent.json`` is checked for its type, and the grammar it names must be a
        file inside ``path`` (``agents.saved.member_path``).

        Raises:
            AgentError: ``path/agent.json`` is missing, not a PCFG policy, or malformed.
            GrammarError: the grammar file is not a valid grammar.
        """
        directory = Path(path)
        meta = read_metadata(directory, "PCFG policy", FORMAT, FORMAT_VERSION)
        names = entry(meta, "primitive_names", list, directory)
        if not all(isinstance(name, str) for name in names):
            raise AgentError(f"{directory / 'agent.json'}: primitive_names must all be strings")
        return cls(
            read_grammar(member_path(meta, "grammar", directory)),
            names,
            use_masks=entry(meta, "use_masks", bool, directory),
            mode=entry(meta, "mode", str, directory),
            rng=rng,
            kind=entry(meta, "agent", str, directory),
        )


def build(request: BuildRequest) -> BuiltAgent:
    """The ``pcfg`` agent kind (``agents.registry``): the policy of the induced grammar.

    It takes no env step: its cost is the demonstrations and the induction's seconds.
    """
    grammar = parse_grammar(request.grammar_text, f"<induced grammar, seed {request.seed}>")
    policy = PCFGPolicy(grammar, request.primitive_names, rng=np.random.default_rng(request.seed))
    policy.save(request.out_dir / "agent")
    return BuiltAgent(
        policy, demonstrations=len(request.demonstrations), wall_clock_s=request.induction_s
    )


def load(path: Path, rng: np.random.Generator | None = None) -> PCFGPolicy:
    """The ``pcfg`` agent kind's loader (``agents.registry``)."""
    return PCFGPolicy.load(path, rng)
