"""Generalisation curves: how each demonstration-based agent's language and success grow with the
number of demonstrations it learns from.

For each count ``k`` and seed, ``k`` demonstrations are drawn from a pool (the seed's permutation
of the pool, its first ``k``: the draws of one seed are nested, so a curve adds demonstrations
rather than resampling them), every demonstration-based agent is built from them, and one job
per (agent, k, seed) measures

- its language against the task's valid sentences (``env.unwrapped.valid_sequences()``):
  ``precision`` (the probability that a sentence it generates is valid) and ``recall`` (the
  share of the valid sentences it generates with positive probability). For the sequence agents
  these are exact (:func:`agents.language.score_model_language`): the PCFG's and the beam
  grammar's next-primitive distribution is the grammar's prefix probability (Earley), so the
  language is the grammar's, finite or not; replay's is its prefix tree, i.e. the distinct
  demonstrations; the n-gram's is the support of its (unmasked) Markov chain. They also get the
  size and precision of the model's support where it is finite and no longer than the valid
  sentences. BC chooses from observations, so its language is sampled from its physics
  rollouts (the ``episodes`` evaluation episodes, the count stated in ``language_method``); BC
  is omitted when ``episodes`` is 0.
- its success in physics over ``episodes`` random situations (reset seeds shared by every agent
  and count at one seed, so the agents meet the same situations), with a 95% Wilson interval.

The jobs run on the studies' executor (:func:`experiments.studies.jobs.run_jobs`: local worker
processes, or Ray). Each job writes its row as it finishes (``runs/<name>.json``), so an
interruption loses only the jobs that were running. The table, summary and plot:
:mod:`experiments.studies.generalization.report`; the defaults of a run and the agents whose
language is sampled from rollouts: :mod:`experiments.studies.generalization.settings`.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.induction import induce_for_task
from agents.registry import AGENT_KINDS, BuildRequest, build_agent, check_agent_names
from envs.registry import TaskSpec, get_task, make_env
from experiments.studies.errors import StudyError
from experiments.studies.generalization.report import write_generalization_report
from experiments.studies.generalization.settings import generalization_settings
from experiments.studies.jobs import run_jobs

PAPER_PRIOR = "grammar-poisson"
"""The prior of the paper's settings (``agents.induction.paper_settings``)."""


def rollout_agents() -> frozenset[str]:
    """Agents whose language is not a property of a sequence model: sampled from physics
    rollouts (the settings' ``rollout_agents``)."""
    return frozenset(generalization_settings().rollout_agents)


def demonstration_agents() -> tuple[str, ...]:
    """The agent kinds built from demonstrations alone (no env training): pcfg, replay, ngram,
    bc, beam. ``grammar-ppo`` also uses demonstrations but trains in the env, so it is left to
    ``compare``."""
    return tuple(
        name
        for name, kind in AGENT_KINDS.items()
        if kind.uses_demonstrations and not kind.trainable
    )


def demonstration_pool(
    task: TaskSpec, size: int, demonstrations: Sequence[Sequence[str]] | None = None
) -> tuple[tuple[str, ...], ...]:
    """The demonstrations the draws come from: ``demonstrations`` (a DEMOS file's) if given;
    else, for a task that chooses its demonstrations per situation (the v1 tasks), the pool
    ``compare`` uses (``TaskSpec.comparison_demonstrations``: 16 shipped recordings in random
    situations); else ``size`` scripted ones in recording order
    (``TaskSpec.demonstration_sequences``).

    Raises:
        StudyError: no demonstrations given for a task that chooses them per situation and
            ships no pool, or fewer than ``size``.
    """
    if demonstrations is None:
        if task.demonstrations and not task.demonstration_chooser:
            return tuple(task.demonstration_sequences(size))
        if not task.comparison_demonstrations:
            raise StudyError(
                f"task {task.name!r} chooses its demonstrations per situation: record them "
                f"('mpgrammar demos {task.name} --n {size}') and pass the DEMOS file"
            )
        demonstrations = task.compared_demonstrations().sequences
        source = f"task {task.name!r} ships {len(demonstrations)} (pass a DEMOS file for more)"
    else:
        source = f"the DEMOS file holds {len(demonstrations)}"
    pool = tuple(tuple(d) for d in demonstrations)
    if len(pool) < size:
        raise StudyError(f"{size} demonstrations asked for, {source}")
    return pool


def draw_demonstrations(
    pool: Sequence[tuple[str, ...]], counts: Sequence[int], seed: int
) -> dict[int, tuple[tuple[str, ...], ...]]:
    """For each count ``k``, the first ``k`` of the seed's permutation of ``pool`` (nested).

    Raises:
        StudyError: a count < 1 or larger than the pool.
    """
    for k in counts:
        if not 1 <= k <= len(pool):
            raise StudyError(f"cannot draw {k} of {len(pool)} demonstrations")
    order = np.random.default_rng(seed).permutation(len(pool))
    return {k: tuple(pool[i] for i in order[:k]) for k in counts}


@dataclass(frozen=True, slots=True)
class GeneralizationJob:
    """One (agent, count, seed) cell; plain values, for a worker process or Ray."""

    task: str
    env_id: str
    agent: str
    demos: int
    seed: int
    demonstrations: tuple[tuple[str, ...], ...]
    episodes: int
    eval_seed: int
    induction_iterations: int
    out_dir: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    prior: str | None = None
    """The pcfg induction's prior (None: the paper's, ``grammar-poisson``)."""

    @property
    def label(self) -> str:
        return f"{self.task} {self.agent} k={self.demos} seed {self.seed}"

    @property
    def name(self) -> str:
        return f"{self.task}-{self.agent}-k{self.demos}-seed{self.seed}"


def run_generalization_job(job: GeneralizationJob) -> dict[str, Any]:
    """Build one agent from the job's demonstrations and measure its language and success.

    Returns:
        the row of ``generalization.csv`` (also written to ``runs/<name>.json``).

    Raises:
        StudyError: whatever failed, its message prefixed by the job's label.
    """
    try:
        return _run(job)
    except Exception as error:  # noqa: BLE001  (the executor reports it; the label names the cell)
        raise StudyError(f"{job.label}: {type(error).__name__}: {error}") from error


def _run(job: GeneralizationJob) -> dict[str, Any]:
    from agents.evaluation import run_episode, wilson_interval
    from agents.gating import configure_torch
    from agents.language import score_model_language, score_rollouts
    from agents.sequence_policy import SentenceModel
    from mpgrammar.files import write_text_atomic

    configure_torch()
    started = time.perf_counter()
    task = get_task(job.task)
    kind = AGENT_KINDS[job.agent]
    env = make_env(job.env_id, **job.env_kwargs)
    try:
        # the task's rule (``TaskSpec.language``) for an env without the method (test envs)
        own = getattr(env.unwrapped, "valid_sequences", None)
        valid = tuple(own()) if own is not None else task.language
        grammar_text, induction_s = "", 0.0
        if kind.uses_grammar:
            grammar_text, induction_s = induce_for_task(
                task, job.demonstrations, job.seed, job.induction_iterations, job.prior
            )
        run_dir = Path(job.out_dir) / "runs"
        built = build_agent(
            BuildRequest(
                kind=job.agent,
                task=job.task,
                env_id=job.env_id,
                seed=job.seed,
                out_dir=run_dir / job.name,
                primitive_names=tuple(env.get_wrapper_attr("primitive_names")),
                demonstrations=job.demonstrations,
                grammar_text=grammar_text,
                induction_s=induction_s,
                env_kwargs=job.env_kwargs,
            )
        )
        build_s = time.perf_counter() - started
        agent = built.agent
        wrap = getattr(agent, "wrap_env", None)
        episode_env = wrap(env) if wrap is not None else env
        runs = [run_episode(agent, episode_env, job.eval_seed + i) for i in range(job.episodes)]
    finally:
        env.close()
    model = getattr(agent, "model", None)
    if isinstance(model, SentenceModel):
        score = score_model_language(model, valid)
    else:
        score = score_rollouts([r.sequence for r in runs], [r.success for r in runs], valid)
    successes = sum(r.success for r in runs)
    low, high = wilson_interval(successes, job.episodes)
    row = {
        "task": job.task,
        "agent": job.agent,
        "demos": job.demos,
        "seed": job.seed,
        "prior": (job.prior or PAPER_PRIOR) if kind.uses_grammar else "",
        "precision": score.precision,
        "recall": score.recall,
        "success": successes / job.episodes if job.episodes else None,
        "episodes": job.episodes,
        "successes": successes,
        "success_low": low if job.episodes else None,
        "success_high": high if job.episodes else None,
        "support_size": score.support_size,
        "support_precision": score.support_precision,
        "language_method": score.method,
        "valid_sentences": len(valid),
        "distinct_demonstrations": len(set(job.demonstrations)),
        # one character per episode, reset seed eval_seed + i: "1" success, "0" failure (the
        # agents of one seed meet the same situations, so their outcomes pair)
        "episode_successes": "".join("1" if r.success else "0" for r in runs),
        "eval_seed": job.eval_seed,
        "build_s": round(build_s, 2),
        "wall_clock_s": round(time.perf_counter() - started, 2),
    }
    run_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(run_dir / f"{job.name}.json", json.dumps(row) + "\n", StudyError, "row")
    # compare's executor reports this in its progress line
    measured = row["success"] if row["success"] is not None else float("nan")
    return {**row, "eval_success_rate": measured}


@dataclass(frozen=True, slots=True)
class GeneralizationResult:
    """The rows, the failed jobs, the agents left out and why, and where the files went."""

    rows: tuple[dict[str, Any], ...]
    failures: tuple[dict[str, Any], ...]
    omitted: dict[str, str]
    out_dir: Path
    wall_clock_s: float


def build_generalization_jobs(
    task: TaskSpec,
    pool: Sequence[tuple[str, ...]],
    counts: Sequence[int],
    seeds: Sequence[int],
    agents: Sequence[str],
    episodes: int,
    out_dir: Path,
    induction_iterations: int = 400,
    env_kwargs: dict[str, Any] | None = None,
    prior: str | None = None,
) -> list[GeneralizationJob]:
    """Every (agent, count, seed) job; the seed's draws are nested (:func:`draw_demonstrations`)."""
    from agents.training import EVAL_SEED_OFFSET

    jobs = []
    for seed in seeds:
        draws = draw_demonstrations(pool, counts, seed)
        for k in counts:
            for agent in agents:
                jobs.append(
                    GeneralizationJob(
                        task=task.name,
                        env_id=task.env_id,
                        agent=agent,
                        demos=k,
                        seed=seed,
                        demonstrations=draws[k],
                        episodes=episodes,
                        eval_seed=2 * EVAL_SEED_OFFSET + 1000 * seed,
                        induction_iterations=induction_iterations,
                        out_dir=str(out_dir),
                        env_kwargs=dict(env_kwargs or {}),
                        prior=prior,
                    )
                )
    # physics-heavy jobs (bc collects its pairs in physics; many demos) first
    rollout = rollout_agents()
    return sorted(jobs, key=lambda j: (j.agent not in rollout, -j.demos))


def generalization(
    task: str,
    counts: Sequence[int] | None = None,
    seeds: int | None = None,
    out_dir: str | Path = "results/generalization",
    agents: Sequence[str] | None = None,
    episodes: int | None = None,
    demonstrations: Sequence[Sequence[str]] | None = None,
    workers: int | None = None,
    ray_address: str | None = None,
    induction_iterations: int | None = None,
    progress: Callable[[str], None] = lambda message: None,
    env_kwargs: dict[str, Any] | None = None,
    task_spec: TaskSpec | None = None,
    prior: str | None = None,
) -> GeneralizationResult:
    """Run the generalisation grid of one task and write its table, summary and plot.

    Writes ``out_dir/generalization.csv`` (one row per agent, count and seed),
    ``generalization.md`` (means over seeds; success pooled over seeds with its Wilson
    interval), ``generalization.png`` and each job's row and agent under ``runs/``.

    Args:
        task: a registered task (``envs.registry``).
        counts: numbers of demonstrations, each >= 1 and at most the pool's size (None, and
            the other arguments that are None: the settings' defaults).
        seeds: number of seeds (0, 1, ...): each draws its own demonstrations and seeds the
            agents and the evaluation situations.
        out_dir: the output directory.
        agents: demonstration-based agent kinds (default: :func:`demonstration_agents`).
        episodes: physics episodes per job; 0 measures languages only (and omits ``bc``).
        demonstrations: the pool (a DEMOS file's demonstrations); default: the task's
            scripted ones (``max(counts)`` of them, in recording order).
        workers: local processes (``os.cpu_count()`` if None; 1 runs in this process).
        ray_address: run the jobs on this Ray cluster instead.
        induction_iterations: MCMC iterations of the pcfg agent's induction.
        progress: called with one line per finished job.
        env_kwargs: passed to ``gym.make``.
        task_spec: an explicit task instead of ``task`` (tests use symbolic envs).
        prior: the prior of the pcfg agent's induction (``grammar.priors.PRIORS``; None: the
            paper's, ``grammar-poisson``); the other agents do not use it.

    Raises:
        StudyError: an agent that is not demonstration-based, bad counts, too few
            demonstrations, no seeds, an unknown prior, or every job failed.
        AgentError: an unknown agent.
    """
    defaults = generalization_settings()
    counts = defaults.counts if counts is None else counts
    seeds = defaults.seeds if seeds is None else seeds
    episodes = defaults.episodes if episodes is None else episodes
    if induction_iterations is None:
        induction_iterations = defaults.induction_iterations
    started = time.perf_counter()
    spec = task_spec if task_spec is not None else get_task(task)
    allowed = demonstration_agents()
    chosen = check_agent_names(allowed if agents is None else agents)
    for name in chosen:
        if name not in allowed:
            raise StudyError(
                f"agent {name!r} is not built from demonstrations alone "
                f"(choose from {', '.join(allowed)})"
            )
    if seeds < 1 or not counts or episodes < 0:
        raise StudyError("generalization needs >= 1 seed, >= 1 count and episodes >= 0")
    if prior is not None:
        from grammar.priors import PRIORS

        if prior not in PRIORS:
            raise StudyError(f"unknown prior {prior!r} (choose from {', '.join(PRIORS)})")
    omitted: dict[str, str] = {}
    if episodes == 0:
        for name in sorted(rollout_agents() & set(chosen)):
            omitted[name] = (
                "its language is sampled from physics rollouts and its pairs are collected in "
                "physics; with 0 episodes there are none"
            )
        chosen = tuple(name for name in chosen if name not in omitted)
    pool = demonstration_pool(spec, max(counts), demonstrations)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    jobs = build_generalization_jobs(
        spec,
        pool,
        sorted(set(counts)),
        range(seeds),
        chosen,
        episodes,
        out,
        induction_iterations,
        env_kwargs,
        prior,
    )
    n_workers = workers if workers is not None else min(len(jobs), os.cpu_count() or 1)
    done = run_jobs(jobs, n_workers, ray_address, progress, runner=run_generalization_job)
    rows = [row for row in done if "error" not in row]
    failures = [row for row in done if "error" in row]
    if not rows:
        raise StudyError(f"every job failed; the first: {failures[0]['error']}")
    order = {name: i for i, name in enumerate(chosen)}
    rows.sort(key=lambda r: (order[r["agent"]], r["demos"], r["seed"]))
    write_generalization_report(rows, out, spec.name, omitted, failures)
    return GeneralizationResult(
        rows=tuple(rows),
        failures=tuple(failures),
        omitted=omitted,
        out_dir=out,
        wall_clock_s=time.perf_counter() - started,
    )
