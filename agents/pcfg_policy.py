"""The induced PCFG as a policy over an env's discrete primitives.

Each step the policy asks the grammar for the distribution of the next primitive given the
primitives executed so far in the episode (the parser's prefix probabilities), optionally keeps
only the primitives the env's ``action_masks()`` calls feasible, renormalises, and samples (or,
with ``deterministic=True``, takes the most probable primitive, the lowest index on ties).

History. ``predict`` follows SB3's recurrent-policy contract: the returned ``state`` carries,
per env, the primitives this policy returned since the episode began, and the caller passes it
back with ``episode_start`` set at the first step of every episode (as SB3's
``evaluate_policy`` does); ``state=None`` starts fresh histories. The policy assumes the env
executes the primitive it returned.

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
(``agents.saved``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.errors import AgentError
from agents.next_primitive import NextPrimitiveModel
from agents.registry import BuildRequest, BuiltAgent
from agents.saved import entry, member_path, read_metadata, write_metadata
from grammar.model import Grammar
from grammar.sampling import sample
from grammar.text import parse_grammar, read_grammar, write_grammar

MODES = ("closed-loop", "open-loop")
FORMAT = "mpgrammar.pcfg_policy"
FORMAT_VERSION = 1
MAX_PLAN_LENGTH = 10_000


@dataclass(frozen=True, slots=True)
class PCFGState:
    """One env's episode as the policy sees it.

    Args:
        history: every primitive (action index) returned in this episode, in order.
        sentence: the primitives of the current sentence (a suffix of ``history``).
        plan: open loop only: the primitives of the sampled sentence still to execute.
        fallback_steps: steps where the grammar offered no feasible primitive.
    """

    history: tuple[int, ...] = ()
    sentence: tuple[int, ...] = ()
    plan: tuple[int, ...] = ()
    fallback_steps: int = 0


class PCFGPolicy:
    """A PCFG choosing the next primitive; SB3-like ``predict``.

    Args:
        grammar: the (induced) grammar; its terminals must be names in ``primitive_names``.
        primitive_names: the env's primitives in action-index order
            (``env.unwrapped.primitive_names``).
        use_masks: restrict choices to the ``action_masks`` passed to :meth:`predict`.
        mode: ``"closed-loop"`` (re-plan every step) or ``"open-loop"`` (one sentence per reset).
        rng: the source of randomness for sampling; a fresh unseeded one if None.

    Raises:
        AgentError: unknown mode or a grammar terminal that is not a primitive.
    """

    uses_masks: bool

    def __init__(
        self,
        grammar: Grammar,
        primitive_names: Sequence[str],
        use_masks: bool = True,
        mode: str = "closed-loop",
        rng: np.random.Generator | None = None,
    ) -> None:
        if mode not in MODES:
            raise AgentError(f"unknown PCFG policy mode {mode!r} (choose from {', '.join(MODES)})")
        self.model = NextPrimitiveModel(grammar, primitive_names)
        self.grammar = grammar
        self.primitive_names = tuple(primitive_names)
        self.use_masks = use_masks
        self.mode = mode
        self.uses_masks = use_masks and mode == "closed-loop"
        self.rng = rng if rng is not None else np.random.default_rng()

    # -- the distribution ---------------------------------------------------------------------

    def action_distribution(
        self, sentence: Sequence[int], action_mask: NDArray[np.bool_] | None = None
    ) -> NDArray[np.float64]:
        """The closed-loop choice distribution after ``sentence``: ``(n_actions,)``, sums to 1.

        The grammar's next-primitive distribution (``<end>`` dropped, see the module
        docstring), restricted to ``action_mask`` when given and renormalised; uniform over the
        mask when nothing of the grammar's support is left.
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
        allowed = mask if mask is not None and mask.any() else np.ones(probs.shape, dtype=bool)
        return base, allowed / allowed.sum(), True

    # -- SB3-like interface -------------------------------------------------------------------

    def predict(
        self,
        observation: Any,
        state: Sequence[PCFGState] | None = None,
        episode_start: Any = None,
        deterministic: bool = False,
        action_masks: Any = None,
    ) -> tuple[NDArray[np.int64], tuple[PCFGState, ...]]:
        """The next primitive for each env.

        Args:
            observation: ``(obs_dim,)`` for one env or ``(n_envs, obs_dim)``; only its batch
                size is used (the grammar conditions on the history, not on the observation).
            state: the state returned by the previous call, or None for fresh episodes.
            episode_start: ``(n_envs,)`` bool; True resets that env's history.
            deterministic: greedy instead of sampled.
            action_masks: ``(n_actions,)`` or ``(n_envs, n_actions)`` feasibility masks; used
                when the policy was built with ``use_masks`` (closed loop only).

        Returns:
            ``(actions, state)``: actions ``()`` for one env or ``(n_envs,)``; the new state,
            one :class:`PCFGState` per env.
        """
        obs = np.asarray(observation)
        batched = obs.ndim > 1
        n_envs = obs.shape[0] if batched else 1
        states = list(state) if state is not None else [PCFGState() for _ in range(n_envs)]
        if len(states) != n_envs:
            raise AgentError(f"state holds {len(states)} envs, the observation {n_envs}")
        starts = (
            np.zeros(n_envs, dtype=bool)
            if episode_start is None
            else np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (n_envs,))
        )
        masks = None
        if self.uses_masks and action_masks is not None:
            masks = np.asarray(action_masks, dtype=bool).reshape(n_envs, -1)
        actions = np.zeros(n_envs, dtype=np.int64)
        for i in range(n_envs):
            current = PCFGState() if starts[i] else states[i]
            mask = None if masks is None else masks[i]
            if self.mode == "open-loop":
                actions[i], states[i] = self._step_open_loop(current, deterministic)
            else:
                actions[i], states[i] = self._step_closed_loop(current, mask, deterministic)
        return (actions if batched else actions.reshape(())), tuple(states)

    def _step_closed_loop(
        self, state: PCFGState, mask: NDArray[np.bool_] | None, deterministic: bool
    ) -> tuple[int, PCFGState]:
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
            "pcfg",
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
