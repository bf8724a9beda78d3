"""The one table of agent kinds: ``evaluate``, ``train``, the studies (``experiments.studies``)
and their reports take their names, and how to obtain and load each agent, from here (rl-zoo3
keeps its ``ALGOS`` table for the same reason).

An agent kind says what it learns from and names two functions by ``module:function`` strings
(resolved when used, so listing the kinds imports neither torch nor SB3):

- ``build(request: BuildRequest) -> BuiltAgent``: obtain the agent (induce, fit or train) and
  report what that cost;
- ``load(path, rng) -> agent``: read an agent its ``build`` saved.

Adding an agent kind: its module with those two functions, and one :class:`AgentKind` line in
:data:`AGENT_KINDS`.

Kinds that are one agent with different settings share its module and name their setting in
``options``, which that module's ``build`` passes to the agent
(:func:`agents.demonstration_policy.build_saved`). Their names: the family's name is its default
(``ngram``, the bigram, as it always was), and another setting is appended to it (``ngram3``, the
order-3 chain), so that every table lists both.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.errors import AgentError
from agents.saved import saved_kind
from envs.registry import load_entry_point


@dataclass(frozen=True, slots=True)
class BuildRequest:
    """Everything an agent kind may need to obtain an agent for one task and seed.

    Attributes:
        kind: the agent kind's name.
        task: the task's name (``envs.registry``).
        env_id: the task's registered env.
        seed: seeds the agent's learning and randomness.
        out_dir: the run's directory; the agent is saved in ``out_dir/agent``.
        primitive_names: the env's primitives in action order.
        demonstrations: the labelled primitive sequences the demonstration-based agents learn
            from.
        grammar_text: the grammar induced from ``demonstrations`` (text format), for the kinds
            that use it (``uses_grammar``); induced once per task and seed, shared by them.
        induction_s: seconds the induction of ``grammar_text`` took.
        ppo_steps: training env steps (PPO kinds).
        eval_every: env steps between learning-curve evaluations (PPO kinds).
        curve_episodes: episodes per learning-curve evaluation.
        language: the task's valid sequences (coverage columns of the curve).
        env_kwargs: passed to ``gym.make``.
        ppo_defaults: the task's PPO settings (PPO kinds: e.g. its tuned ones, fitted to
            ``ppo_steps`` by ``agents.ppo_settings``; empty: the defaults).
    """

    kind: str
    task: str
    env_id: str
    seed: int
    out_dir: Path
    primitive_names: tuple[str, ...] = ()
    demonstrations: tuple[tuple[str, ...], ...] = ()
    grammar_text: str = ""
    induction_s: float = 0.0
    ppo_steps: int = 0
    eval_every: int = 0
    curve_episodes: int = 0
    language: tuple[tuple[str, ...], ...] = ()
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    ppo_defaults: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class BuiltAgent:
    """An agent and what it cost to obtain.

    Attributes:
        agent: has the evaluation interface of :mod:`agents.evaluation`.
        demonstrations: demonstrations it learned from (0 for pure RL).
        env_steps: env steps (primitives) spent obtaining it.
        physics_steps: physics steps spent obtaining it.
        wall_clock_s: seconds spent obtaining it.
        curve: learning-curve rows (``agents.training.CURVE_FIELDS``), empty without training.
        steps_to_90: env steps of the first curve point at >= 90% success, None if never.
    """

    agent: Any
    demonstrations: int
    env_steps: int = 0
    physics_steps: int = 0
    wall_clock_s: float = 0.0
    curve: tuple[dict[str, float], ...] = ()
    steps_to_90: int | None = None


@dataclass(frozen=True, slots=True)
class AgentKind:
    """One kind of agent.

    Attributes:
        name: its name on the command line and in tables.
        summary: one line for ``--help`` and the README.
        build: ``module:function`` of its ``build(request) -> BuiltAgent``.
        load: ``module:function`` of its ``load(path, rng) -> agent``.
        trainable: it learns in the env (``mpgrammar train`` trains it; it has a learning curve).
        uses_demonstrations: it learns from the demonstrations.
        uses_grammar: it needs the grammar induced from the demonstrations.
        options: ``(keyword, value)`` pairs its ``build`` passes to the agent's constructor (the
            n-gram kinds' ``order``); read by the kinds built with
            :func:`agents.demonstration_policy.build_saved`, empty for the others.
    """

    name: str
    summary: str
    build: str
    load: str
    trainable: bool = False
    uses_demonstrations: bool = False
    uses_grammar: bool = False
    options: tuple[tuple[str, Any], ...] = ()


AGENT_KINDS: dict[str, AgentKind] = {
    kind.name: kind
    for kind in (
        AgentKind(
            "pcfg",
            "the induced PCFG as a closed-loop policy (next-primitive distribution, masked)",
            build="agents.pcfg_policy:build",
            load="agents.pcfg_policy:load",
            uses_demonstrations=True,
            uses_grammar=True,
        ),
        AgentKind(
            "ppo",
            "stable-baselines3 PPO with an MLP on the observation",
            build="agents.training:build",
            load="agents.gating:load",
            trainable=True,
        ),
        AgentKind(
            "maskable-ppo",
            "sb3-contrib MaskablePPO with the env's feasibility masks",
            build="agents.training:build",
            load="agents.gating:load",
            trainable=True,
        ),
        AgentKind(
            "grammar-ppo",
            "MaskablePPO masked by feasibility AND the induced grammar's next-primitive support",
            build="agents.training:build",
            load="agents.gating:load",
            trainable=True,
            uses_demonstrations=True,
            uses_grammar=True,
        ),
        AgentKind(
            "replay",
            "a prefix tree of the demonstrations: replays one consistent with the mask",
            build="agents.replay:build",
            load="agents.replay:load",
            uses_demonstrations=True,
        ),
        AgentKind(
            "ngram",
            "a masked Markov chain over primitives of order 2 (bigram) from the demonstrations",
            build="agents.ngram:build",
            load="agents.ngram:load",
            uses_demonstrations=True,
            options=(("order", 2),),
        ),
        AgentKind(
            "ngram3",
            "a masked Markov chain over primitives of order 3 (trigram) from the demonstrations",
            build="agents.ngram:build",
            load="agents.ngram:load",
            uses_demonstrations=True,
            options=(("order", 3),),
        ),
        AgentKind(
            "alergia",
            "ALERGIA's state-merging probabilistic automaton (AALpy) of the demonstrations, masked",
            build="agents.alergia:build",
            load="agents.alergia:load",
            uses_demonstrations=True,
        ),
        AgentKind(
            "bc",
            "behaviour cloning: an MLP from observation to primitive on the demonstrations, masked",
            build="agents.bc:build",
            load="agents.bc:load",
            uses_demonstrations=True,
        ),
        AgentKind(
            "beam",
            "the model-merging beam-search grammar (Stolcke) as a closed-loop policy",
            build="agents.beam:build",
            load="agents.beam:load",
            uses_demonstrations=True,
        ),
    )
}
"""Every agent kind, in the order of the tables."""


def agent_names(trainable: bool | None = None) -> tuple[str, ...]:
    """The kinds' names (only the trainable ones, or only the others, when asked)."""
    return tuple(
        name
        for name, kind in AGENT_KINDS.items()
        if trainable is None or kind.trainable == trainable
    )


def get_agent_kind(name: str) -> AgentKind:
    """The agent kind called ``name``.

    Raises:
        AgentError: no such kind.
    """
    try:
        return AGENT_KINDS[name]
    except KeyError:
        known = ", ".join(AGENT_KINDS)
        raise AgentError(f"unknown agent {name!r} (choose from {known})") from None


def check_agent_names(names: Sequence[str]) -> tuple[str, ...]:
    """``names`` if every one is a kind.

    Raises:
        AgentError: naming the first unknown one.
    """
    for name in names:
        get_agent_kind(name)
    return tuple(names)


def build_agent(request: BuildRequest) -> BuiltAgent:
    """Obtain an agent of ``request.kind`` (its kind's ``build``)."""
    build = load_entry_point(get_agent_kind(request.kind).build)
    return build(request)


def load_agent(kind: str, path: str | Path, rng: np.random.Generator | None = None) -> Any:
    """Read a saved agent of ``kind`` from the directory ``path``.

    Raises:
        AgentError: unknown kind, or the directory does not hold such an agent.
    """
    load = load_entry_point(get_agent_kind(kind).load)
    return load(Path(path), rng)


def load_saved_agent(path: str | Path, rng: np.random.Generator | None = None) -> Any:
    """Read the agent saved in the directory ``path``, whatever its kind (``agent.json`` says).

    Raises:
        AgentError: the directory holds no saved agent of a known kind.
    """
    return load_agent(saved_kind(path), path, rng)
