"""The comparison: every agent on both tasks over several seeds, as independent jobs.

The grid is seeds x tasks x agents. For each (task, seed) the grammar is first induced from the
task's scripted demonstrations (a few seconds, in this process); then every (task, seed, agent)
is one job: the PCFG agent is evaluated with the induced grammar, each PPO variant trains for
the budget's env steps (grammar-ppo with the same induced grammar as its mask) and is then
evaluated. Jobs run in a local process pool, or as Ray tasks when ``ray_address`` is given
(Ray is the optional extra ``mpgrammar[ray]``, imported only then).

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

CI's check (:func:`check_comparison`): every (agent, task) cell the budget lists is in the table,
and on every task the Wilson 95% lower bound of the PCFG agent's success is at least the task's
``pcfg_bar``. The PCFG row is evaluated on ``checked_episodes`` episodes, enough that one
episode more or less does not move a measured success across the bar (see the README).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.errors import AgentError
from agents.registry import (
    BuildRequest,
    agent_names,
    build_agent,
    check_agent_names,
    get_agent_kind,
)
from agents.report import write_report
from envs.registry import ComparisonBudget, TaskSpec, get_task, make_env, tasks
from grammar.files import write_text_file


@dataclass(frozen=True, slots=True)
class Budget:
    """How much each run may spend.

    Attributes:
        name: ``ci`` or ``full``; each task's PPO steps and curve spacing at this budget come
            from the task (``TaskSpec.comparison``).
        curve_episodes: episodes per learning-curve evaluation.
        final_episodes: episodes of the final evaluation of every agent.
        seeds: default number of seeds.
        induction_iterations: MCMC iterations of the grammar induction.
        ppo_steps: if set, the PPO steps of every task instead of the task's own (tests).
        eval_every: if set, the curve spacing of every task instead of the task's own.
    """

    name: str
    curve_episodes: int
    final_episodes: int
    seeds: int
    induction_iterations: int = 400
    ppo_steps: int | None = None
    eval_every: int | None = None
    checked_episodes: int | None = None

    def for_task(self, task: TaskSpec) -> ComparisonBudget:
        """The task's budget at this budget's name, every field filled: the task's own values
        (``TaskSpec.comparison``) where it sets them, else this budget's; ``ppo_steps``,
        ``eval_every`` and ``checked_episodes`` set here override the task's (tests)."""
        if self.name in task.comparison:
            own = task.budget(self.name)
        elif self.ppo_steps is not None and self.eval_every is not None:
            own = ComparisonBudget(self.ppo_steps, self.eval_every)
        else:
            own = task.budget(self.name)  # raises, naming the budgets the task has
        final = own.final_episodes if own.final_episodes is not None else self.final_episodes
        checked = self.checked_episodes or own.checked_episodes or final
        return ComparisonBudget(
            ppo_steps=self.ppo_steps if self.ppo_steps is not None else own.ppo_steps,
            eval_every=self.eval_every if self.eval_every is not None else own.eval_every,
            agents=own.agents,
            final_episodes=final,
            checked_episodes=checked,
            curve_episodes=own.curve_episodes or self.curve_episodes,
            pcfg_bar=own.pcfg_bar,
        )


#: The agent whose row CI checks (``check_comparison``).
CHECKED_AGENT = "pcfg"

# ci: its jobs took 680 CPU seconds on 2026-12-19 (3 tasks, 20 rows; about 6 minutes on two idle
# cores), and the v1 tasks' 113 more (2 tasks, 7 rows; 118 s wall-clock on two cores); the tasks
# set their own agents and episode counts (``TaskSpec.comparison``).
BUDGETS = {
    "ci": Budget("ci", curve_episodes=10, final_episodes=20, seeds=1),
    "full": Budget("full", curve_episodes=20, final_episodes=100, seeds=3),
}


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


def compared_tasks() -> tuple[str, ...]:
    """The tasks ``compare`` runs by default: those with comparison budgets (``TaskSpec``)."""
    return tuple(name for name, spec in tasks().items() if spec.comparison)


def expected_cells(
    budget: str = "ci", task_names: Sequence[str] | None = None
) -> set[tuple[str, str]]:
    """The (agent, task) cells ``compare --budget BUDGET`` runs by default: on each compared
    task, the agents its budget lists (every kind when it lists none)."""
    cells = set()
    for name in compared_tasks() if task_names is None else task_names:
        listed = get_task(name).budget(budget).agents or agent_names()
        cells |= {(agent, name) for agent in listed}
    return cells


def check_comparison(
    rows: Sequence[dict[str, Any]], budget: str = "ci", task_names: Sequence[str] | None = None
) -> list[str]:
    """CI's check of a comparison table (``comparison.csv`` rows, values as read or as
    written): the problems found, empty when it passes.

    Every cell of :func:`expected_cells` must be there, and on every task the Wilson 95% lower
    bound of the checked agent's success must be at least the task's ``pcfg_bar``.
    """
    from agents.evaluation import wilson_interval

    problems = []
    want = expected_cells(budget, task_names)
    have = {(str(r["agent"]), str(r["task"])) for r in rows}
    if want - have:
        problems.append(f"missing rows {sorted(want - have)}")
    for row in rows:
        if row["agent"] != CHECKED_AGENT:
            continue
        successes, episodes = int(row["successes"]), int(row["episodes"])
        low = wilson_interval(successes, episodes)[0]
        bar = get_task(str(row["task"])).budget(budget).pcfg_bar
        if low < bar:
            problems.append(
                f"{CHECKED_AGENT} on {row['task']}: {successes}/{episodes}, Wilson lower bound "
                f"{low:.3f} < {bar}"
            )
    return problems


def induce_for_task(
    task: TaskSpec,
    demonstrations: Sequence[tuple[str, ...]],
    seed: int,
    iterations: int,
    prior: str | None = None,
) -> tuple[str, float]:
    """The grammar induced from the task's demonstrations (text format) and the seconds taken.

    Merges are restricted by the ``can_follow`` relation of the task's shipped library; the
    settings are the paper's for ``task.induction_settings`` (or the task itself); ``prior``
    replaces the paper's prior (None: the paper's, ``grammar-poisson``).
    """
    from agents.induction import induce_from_demonstrations, library_follow_relation
    from grammar.text import format_grammar

    started = time.perf_counter()
    relation = library_follow_relation(task.library_path)
    grammar = induce_from_demonstrations(
        task.name, demonstrations, seed, iterations, relation, prior
    )
    return format_grammar(grammar), time.perf_counter() - started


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
) -> list[Job]:
    """The grid's jobs; with ``agents_given`` False, each task keeps only the agents its budget
    lists (``ComparisonBudget.agents``)."""
    jobs = []
    for task in tasks:
        task_budget = budget.for_task(task)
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
                    if agent == CHECKED_AGENT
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
                    )
                )
    # The longest jobs first, so that the pool is not left waiting on one straggler.
    return sorted(
        jobs,
        key=lambda j: (not get_agent_kind(j.agent).trainable, -j.ppo_steps * len(j.language[0])),
    )


def run_jobs(
    jobs: Sequence[Any],
    workers: int,
    ray_address: str | None,
    progress: Callable[[str], None],
    runner: Callable[[Any], dict[str, Any]] = run_job,
) -> list[dict[str, Any]]:
    """Run the jobs in a process pool (``workers`` > 1), in this process, or on Ray.

    A job is any picklable value with ``task``, ``agent`` and ``seed`` (a :class:`Job` unless
    ``runner`` takes another kind, as ``agents.generalization`` does), and may name itself in
    the progress lines by a ``label``; its row must hold ``eval_success_rate``.

    A job that raises does not stop the others: its row carries ``error`` (the exception's
    type and message) and the report lists it as failed.
    """
    done: list[dict[str, Any]] = []

    def report(job: Any, row: dict[str, Any] | None, error: BaseException | None) -> None:
        if row is None:
            row = {"agent": job.agent, "task": job.task, "seed": job.seed}
            row["error"] = f"{type(error).__name__}: {error}"
            status = f"FAILED ({row['error']})"
        else:
            status = f"success {row['eval_success_rate']:.2f}"
        done.append(row)
        label = getattr(job, "label", f"{job.task} {job.agent} seed {job.seed}")
        progress(f"[{len(done)}/{len(jobs)}] {label}: {status}")

    if ray_address is not None:
        for job, (row, error) in zip(jobs, _run_on_ray(jobs, ray_address, runner), strict=True):
            report(job, row, error)
    elif workers <= 1:
        for job in jobs:
            try:
                report(job, runner(job), None)
            except Exception as error:  # noqa: BLE001  (reported in the table, not lost)
                report(job, None, error)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(runner, job): job for job in jobs}
            for future in as_completed(futures):
                failure = future.exception()
                report(futures[future], None if failure else future.result(), failure)
    return done


def _run_on_ray(
    jobs: Sequence[Any], address: str, runner: Callable[[Any], dict[str, Any]]
) -> list[tuple[dict[str, Any] | None, BaseException | None]]:
    try:
        import ray
    except ImportError:
        raise AgentError(
            'Ray is not installed: pip install "mpgrammar[ray]" (or run the jobs locally)'
        ) from None
    if not ray.is_initialized():
        try:
            ray.init(address=None if address == "local" else address)
        except ConnectionError as error:
            raise AgentError(f"Ray address {address!r}: no Ray cluster there ({error})") from None
    remote = ray.remote(num_cpus=1)(runner)
    pending = [remote.remote(job) for job in jobs]
    results: list[tuple[dict[str, Any] | None, BaseException | None]] = []
    for reference in pending:
        try:
            results.append((ray.get(reference), None))
        except Exception as error:  # noqa: BLE001
            results.append((None, error))
    return results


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
) -> ComparisonResult:
    """Run the comparison grid and write its tables and plot.

    Writes ``out_dir/comparison.md``, ``comparison.csv`` (one row per agent and task),
    ``runs.csv`` (one row per job), ``learning_curves.csv``, ``learning_curves.png``,
    the induced grammars under ``grammars/`` and each run's agent and curve under ``runs/``.

    Args:
        budget: ``ci`` or ``full`` (see ``BUDGETS``), or a :class:`Budget`.
        seeds: number of seeds (0, 1, ...); the budget's default if None.
        out_dir: the output directory.
        ray_address: run the jobs as Ray tasks on this cluster (``auto``, an address, or
            ``local`` for a fresh local Ray); None for the local process pool.
        workers: processes of the local pool; ``os.cpu_count()`` if None; 1 runs in-process.
        tasks: task names (``envs.registry``; default: every task).
        agents: agent kinds (``agents.registry``); default: on each task, the kinds its budget
            lists (every kind when it lists none).
        task_specs: explicit tasks instead of ``tasks`` (tests use symbolic envs).
        progress: called with one line per finished step.
        env_kwargs: passed to ``gym.make`` for every env.
    """
    if isinstance(budget, str) and budget not in BUDGETS:
        raise AgentError(f"unknown budget {budget!r} (choose from {', '.join(BUDGETS)})")
    agents_given = agents is not None
    agents = check_agent_names(agent_names() if agents is None else agents)
    started = time.perf_counter()
    spec = BUDGETS[budget] if isinstance(budget, str) else budget
    if task_specs is not None:
        specs = list(task_specs)
    else:
        specs = [get_task(t) for t in (compared_tasks() if tasks is None else tasks)]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seed_list = list(range(seeds if seeds is not None else spec.seeds))
    jobs = build_jobs(spec, seed_list, specs, agents, out, progress, env_kwargs, agents_given)
    n_workers = workers if workers is not None else min(len(jobs), os.cpu_count() or 1)
    done = run_jobs(jobs, n_workers, ray_address, progress)
    runs = [row for row in done if "error" not in row]
    failures = [row for row in done if "error" in row]
    if not runs:
        raise AgentError(f"every job failed; the first: {failures[0]['error']}")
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
