"""The PCFG agent's training: grammar induction from a task's demonstrations.

The paper's hyper-parameters per task (Section V; issue 3) are the task's own
(``TaskSpec.paper``, ``envs/<task>/__init__.py``), the same for the agent as for the
reproductions (:func:`paper_experiment`): tic-tac-toe eta_calR = 5, eta_R = 2, eta_r = 3, every
eta_op = 1; toolbox eta_calR = 9, eta_R = 2, eta_r = 2, eta_op = 1 for split and merge and 2 for
chunk and insert; the ``grammar-poisson`` prior. The agent runs one chain.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from agents.errors import AgentError
from envs.errors import EnvError
from envs.registry import TaskSpec, get_task, paper_task_names
from grammar.induction import InductionSettings, induce
from grammar.model import Grammar
from grammar.operators import CanFollow
from grammar.reproduce import MIN_OCCURRENCES, SCHEDULE, Experiment
from primitives.library import PrimitiveLibrary


def paper_experiment(task: str) -> Experiment:
    """The paper's experiment on ``task``, from the task's ``PaperSettings``: its
    demonstrations and best grammar in the task's ``data/``, its hyper-parameters with
    ``grammar.reproduce``'s temperature schedule and chunk domains.

    Raises:
        AgentError: no such task, or no paper settings for it.
    """
    try:
        spec = get_task(task)
    except EnvError:
        spec = None
    if spec is None or spec.paper is None:
        raise AgentError(f"no induction settings for task {task!r}")
    paper = spec.paper
    data = spec.folder / "data"
    settings = InductionSettings(
        eta_rules=paper.eta_rules,
        eta_productions=paper.eta_productions,
        eta_length=paper.eta_length,
        operator_weights=dict(paper.operator_weights),
        iterations=paper.iterations,
        schedule=SCHEDULE,
        min_occurrences=MIN_OCCURRENCES,
    )
    return Experiment(
        spec.name,
        data / paper.demos_file,
        data / paper.reference_file,
        settings,
        paper.paper_accepted,
    )


def paper_settings(
    task: str,
    seed: int,
    iterations: int = 400,
    can_follow: CanFollow | None = None,
    prior: str | None = None,
) -> InductionSettings:
    """The paper's settings for ``task`` as one chain of ``iterations`` MCMC iterations.

    Args:
        task: a task with paper settings (``envs.registry.paper_task_names``), or one whose
            ``TaskSpec.induction_settings`` names such a task (``tictactoe-v1`` takes
            tic-tac-toe's settings: the paper's prior belongs to the task, not to the version's
            situations; the kitchen takes the toolbox's).
        seed: the chain's seed.
        iterations: MCMC iterations.
        can_follow: the merge continuity relation (None: every merge allowed).
        prior: a prior of ``grammar.priors.PRIORS`` instead of the paper's
            (``grammar-poisson``); the eta values stay the task's.

    Raises:
        AgentError: no paper settings for ``task``, or an unknown ``prior``.
    """
    from grammar.priors import PRIORS

    if prior is not None and prior not in PRIORS:
        raise AgentError(f"unknown prior {prior!r} (choose from {', '.join(PRIORS)})")
    papers = paper_task_names()
    try:
        name = get_task(task).induction_settings or task
    except EnvError:
        name = task
    if name not in papers:
        raise AgentError(f"no induction settings for task {task!r}")
    settings = paper_experiment(name).settings
    return replace(
        settings,
        prior=settings.prior if prior is None else prior,
        seed=seed,
        iterations=iterations,
        chains=1,
        can_follow=can_follow,
    )


def induce_from_demonstrations(
    task: str,
    demos: Sequence[Sequence[str]],
    seed: int,
    iterations: int = 400,
    can_follow: CanFollow | None = None,
    prior: str | None = None,
) -> Grammar:
    """The best grammar of one MCMC chain with the paper's settings for ``task``.

    Args:
        can_follow: the merge continuity relation (``library_follow_relation``), or None.
        prior: the prior (:func:`paper_settings`; None: the paper's).

    Raises:
        AgentError: no paper settings for ``task``, or an unknown ``prior``.
    """
    settings = paper_settings(task, seed, iterations, can_follow, prior)
    return induce([tuple(d) for d in demos], settings).grammar


def library_follow_relation(path: str | Path) -> frozenset[tuple[str, str]]:
    """The ``can_follow`` relation of the primitive library in ``path`` (for the merges).

    Raises:
        PrimitiveError: the file is missing or not a library.
    """
    return PrimitiveLibrary.load(path).follow_relation()


def induce_for_task(
    task: TaskSpec,
    demonstrations: Sequence[tuple[str, ...]],
    seed: int,
    iterations: int,
    prior: str | None = None,
) -> tuple[str, float]:
    """The grammar induced from the task's demonstrations (text format) and the seconds taken:
    what the grammar-based kinds of one (task, seed) share (``BuildRequest.grammar_text``).

    Merges are restricted by the ``can_follow`` relation of the task's shipped library; the
    settings are the paper's for ``task.induction_settings`` (or the task itself); ``prior``
    replaces the paper's prior (None: the paper's, ``grammar-poisson``).
    """
    from grammar.text import format_grammar

    started = time.perf_counter()
    relation = library_follow_relation(task.library_path)
    grammar = induce_from_demonstrations(
        task.name, demonstrations, seed, iterations, relation, prior
    )
    return format_grammar(grammar), time.perf_counter() - started
