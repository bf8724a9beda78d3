"""The comparison: every agent on every compared task over several seeds, as independent jobs.

The grid is seeds x tasks x agents. For each (task, seed) the grammar is first induced from the
task's demonstrations (a few seconds, in this process); then every (task, seed, agent) is one
job: the PCFG agent is evaluated with the induced grammar, each PPO variant trains for the
budget's env steps (grammar-ppo with the same induced grammar as its mask) and is then
evaluated. Jobs run in a local process pool, or as Ray tasks when ``ray_address`` is given
(:mod:`experiments.studies.jobs`).

Costs in the table: "env steps used" and "physics steps" are what it took to obtain the agent
(training for PPO; the PCFG agent takes no env step: it learns from the demonstrations, whose
count is its own column); "wall-clock" is the seconds to obtain the agent (induction for PCFG,
training with its periodic evaluations for PPO), per seed on average. ``runs.csv`` also holds
each job's CPU seconds (``cpu_s``, training and final evaluation), which unlike wall-clock do
not depend on what else the machine runs.

Every agent executes the task's shipped primitive library, so every row is also charged the
library's recording (``library_demonstrations``, ``library_physics_steps``, from the library's
``recording`` metadata); the demonstration-based rows add the physics steps of their own
demonstrations (``demonstration_physics_steps``). ``total_physics_steps`` adds all the physics
that obtaining the agent took, once: the library's recording, the agent's own demonstrations
where they are not among the library's, and its training.

Every PPO row trains with the task's tuned PPO settings (``experiments.studies.twins``). The
budgets, the agents compared on each task and CI's bars are the comparison's settings
(:mod:`experiments.studies.compare.settings`); CI's check is
:mod:`experiments.studies.compare.check`; the tables and plots,
:mod:`experiments.studies.compare.report`.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.induction import induce_for_task
from agents.registry import (
    BuildRequest,
    agent_names,
    build_agent,
    check_agent_names,
    get_agent_kind,
)
from envs.registry import TaskSpec, get_task, make_env
from experiments.studies.compare.report import write_report
from experiments.studies.compare.settings import Budget, CompareSettings, compare_settings
from experiments.studies.errors import StudyError
from experiments.studies.jobs import run_jobs
from experiments.studies.twins.tuning import tuned_ppo_kwargs
from grammar.files import write_text_file


@dataclass(frozen=True, slots=True)
class Job:
    """One cell of the grid; everything a worker process needs, as plain values."""

    task: str
    env_id: str
    agent: str
    seed: int
    grammar_text: str
    demonstrations: tuple[tuple[str, ...], ...]
    induction_s: float
    language: tuple[tuple[str, ...], ...]
    ppo_steps: int
    eval_every: int
    curve_episodes: int
    final_episodes: int
    out_dir: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    demonstration_episodes: int = 0
    demonstration_physics_steps: int | None = None
    demonstrations_in_library: bool = True
    library_demonstrations: int | None = None
    library_physics_steps: int | None = None
    ppo_defaults: dict[str, Any] = field(default_factory=dict)


def run_job(job: Job) -> dict[str, Any]:
    """Obtain and evaluate one agent; the row of the per-run table plus its learning curve."""
    from agents.evaluation import evaluate_agent
    from agents.gating import configure_torch
    from agents.training import EVAL_SEED_OFFSET

    configure_torch()
    cpu_started = time.process_time()
    kind = get_agent_kind(job.agent)
    env = make_env(job.env_id, **job.env_kwargs)
    eval_seed = 2 * EVAL_SEED_OFFSET + 1000 * job.seed
    request = BuildRequest(
        kind=job.agent,
        task=job.task,
        env_id=job.env_id,
        seed=job.seed,
        out_dir=Path(job.out_dir) / "runs" / f"{job.task}-{job.agent}-seed{job.seed}",
        primitive_names=tuple(env.get_wrapper_attr("primitive_names")),
        demonstrations=job.demonstrations if kind.uses_demonstrations else (),
        grammar_text=job.grammar_text if kind.uses_grammar else "",
        induction_s=job.induction_s if kind.uses_grammar else 0.0,
        ppo_steps=job.ppo_steps,
        eval_every=job.eval_every,
        curve_episodes=job.curve_episodes,
        language=job.language,
        env_kwargs=job.env_kwargs,
        ppo_defaults=job.ppo_defaults,
    )
    built = build_agent(request)
    result = evaluate_agent(built.agent, env, job.final_episodes, eval_seed, language=job.language)
    env.close()
    demonstrated = kind.uses_demonstrations
    own_physics = job.demonstration_physics_steps if demonstrated else 0
    total: int | None = None
    if job.library_physics_steps is not None and own_physics is not None:
        separate = 0 if job.demonstrations_in_library else own_physics
        total = job.library_physics_steps + separate + built.physics_steps
    return {
        "agent": job.agent,
        "task": job.task,
        "seed": job.seed,
        "demonstrations": job.demonstration_episodes if demonstrated else 0,
        "demonstration_sequences": built.demonstrations,
        "demonstration_physics_steps": own_physics,
        "library_demonstrations": job.library_demonstrations,
        "library_physics_steps": job.library_physics_steps,
        "total_physics_steps": total,
        "env_steps": built.env_steps,
        "physics_steps": built.physics_steps,
        "wall_clock_s": built.wall_clock_s,
        "steps_to_90": built.steps_to_90,
        "cpu_s": round(time.process_time() - cpu_started, 1),
        "curve": list(built.curve),
        **{f"eval_{key}": value for key, value in result.to_dict().items()},
    }


@dataclass(frozen=True, slots=True)
class ComparisonResult:
    """The runs and where their tables went."""

    runs: tuple[dict[str, Any], ...]
    failures: tuple[dict[str, Any], ...]
    rows: tuple[dict[str, Any], ...]
    thresholds: tuple[dict[str, Any], ...]
    markdown: str
    out_dir: Path
    wall_clock_s: float


def build_jobs(
    budget: Budget,
    seeds: Sequence[int],
    tasks: Sequence[TaskSpec],
    agents: Sequence[str],
    out_dir: Path,
    progress: Callable[[str], None] = lambda message: None,
    env_kwargs: dict[str, Any] | None = None,
    agents_given: bool = True,
    settings: CompareSettings | None = None,
) -> list[Job]:
    """The grid's jobs; with ``agents_given`` False, each task keeps only the agents its budget
    lists (``TaskBudget.agents``)."""
    chosen = compare_settings() if settings is None else settings
    jobs = []
    for task in tasks:
        task_budget = chosen.for_task(budget, task.name)
        task_agents = [
            a for a in agents if agents_given or not task_budget.agents or a in task_budget.agents
        ]
        if not task_agents:
            continue
        compared = task.compared_demonstrations()
        demonstrations = compared.sequences
        library_demonstrations, library_physics_steps = task.library_recording()
        progress(
            f"{task.name}: {compared.episodes} demonstrations ({len(demonstrations)} sequences, "
            f"{compared.physics_steps} physics steps); library from {library_demonstrations} "
            f"demonstrations, {library_physics_steps} physics steps"
        )
        for seed in seeds:
            grammar_text, induction_s = induce_for_task(
                task, demonstrations, seed, budget.induction_iterations
            )
            progress(f"induced {task.name} grammar, seed {seed}, in {induction_s:.1f} s")
            grammar_dir = out_dir / "grammars"
            grammar_dir.mkdir(parents=True, exist_ok=True)
            write_text_file(grammar_dir / f"{task.name}-seed{seed}.pcfg", grammar_text, "grammar")
            for agent in task_agents:
                final = (
                    task_budget.checked_episodes
                    if agent == chosen.checked_agent
                    else task_budget.final_episodes
                )
                jobs.append(
                    Job(
                        task=task.name,
                        env_id=task.env_id,
                        agent=agent,
                        seed=seed,
                        grammar_text=grammar_text,
                        demonstrations=demonstrations,
                        induction_s=induction_s,
                        language=tuple(task.language),
                        ppo_steps=task_budget.ppo_steps,
                        eval_every=task_budget.eval_every,
                        curve_episodes=int(task_budget.curve_episodes or budget.curve_episodes),
                        final_episodes=int(final or budget.final_episodes),
                        out_dir=str(out_dir),
                        env_kwargs=dict(env_kwargs or {}),
                        demonstration_episodes=compared.episodes,
                        demonstration_physics_steps=compared.physics_steps,
                        demonstrations_in_library=compared.from_library,
                        library_demonstrations=library_demonstrations,
                        library_physics_steps=library_physics_steps,
                        ppo_defaults=tuned_ppo_kwargs(task.name),
                    )
                )
    # The longest jobs first, so that the pool is not left waiting on one straggler.
    return sorted(
        jobs,
        key=lambda j: (not get_agent_kind(j.agent).trainable, -j.ppo_steps * len(j.language[0])),
    )


def compare(
    budget: str | Budget = "ci",
    seeds: int | None = None,
    out_dir: str | Path = "results/compare",
    ray_address: str | None = None,
    workers: int | None = None,
    tasks: Sequence[str] | None = None,
    agents: Sequence[str] | None = None,
    task_specs: Sequence[TaskSpec] | None = None,
    progress: Callable[[str], None] = lambda message: None,
    env_kwargs: dict[str, Any] | None = None,
    settings: CompareSettings | None = None,
) -> ComparisonResult:
    """Run the comparison grid and write its tables and plot.

    Writes ``out_dir/comparison.md``, ``comparison.csv`` (one row per agent and task),
    ``runs.csv`` (one row per job), ``learning_curves.csv``, ``learning_curves.png``,
    the induced grammars under ``grammars/`` and each run's agent and curve under ``runs/``.

    Args:
        budget: a budget's name (``ci``, ``full``: the settings' ``budgets``), or a
            :class:`Budget`.
        seeds: number of seeds (0, 1, ...); the budget's default if None.
        out_dir: the output directory.
        ray_address: run the jobs as Ray tasks on this cluster (``auto``, an address, or
            ``local`` for a fresh local Ray); None for the local process pool.
        workers: processes of the local pool; ``os.cpu_count()`` if None; 1 runs in-process.
        tasks: task names (``envs.registry``; default: those the settings list).
        agents: agent kinds (``agents.registry``); default: on each task, the kinds its budget
            lists (every kind when it lists none).
        task_specs: explicit tasks instead of ``tasks`` (tests use symbolic envs).
        progress: called with one line per finished step.
        env_kwargs: passed to ``gym.make`` for every env.
        settings: the comparison's settings (default: the shipped ``settings.toml``).

    Raises:
        StudyError: an unknown budget, a task without it, or every job failed.
        EnvError: an unknown task.
        AgentError: an unknown agent.
    """
    chosen = compare_settings() if settings is None else settings
    spec = chosen.budget(budget) if isinstance(budget, str) else budget
    agents_given = agents is not None
    agents = check_agent_names(agent_names() if agents is None else agents)
    started = time.perf_counter()
    if task_specs is not None:
        specs = list(task_specs)
    else:
        specs = [get_task(t) for t in (chosen.compared_tasks() if tasks is None else tasks)]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seed_list = list(range(seeds if seeds is not None else spec.seeds))
    jobs = build_jobs(
        spec, seed_list, specs, agents, out, progress, env_kwargs, agents_given, chosen
    )
    n_workers = workers if workers is not None else min(len(jobs), os.cpu_count() or 1)
    done = run_jobs(jobs, n_workers, ray_address, progress, run_job)
    runs = [row for row in done if "error" not in row]
    failures = [row for row in done if "error" in row]
    if not runs:
        raise StudyError(f"every job failed; the first: {failures[0]['error']}")
    rows, thresholds, markdown = write_report(
        runs, out, spec, time.perf_counter() - started, failures
    )
    return ComparisonResult(
        runs=tuple(runs),
        failures=tuple(failures),
        rows=tuple(rows),
        thresholds=tuple(thresholds),
        markdown=markdown,
        out_dir=out,
        wall_clock_s=time.perf_counter() - started,
    )
