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
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from agents.errors import AgentError
from agents.tasks import TASKS, TaskSpec, get_task

AGENTS = ("pcfg", "ppo", "maskable-ppo", "grammar-ppo")
PPO_AGENTS = AGENTS[1:]


@dataclass(frozen=True, slots=True)
class Budget:
    """How much each run may spend.

    Attributes:
        name: ``ci`` or ``full``.
        ppo_steps: training env steps per PPO variant, by task name.
        eval_every: env steps between learning-curve evaluations, by task name.
        curve_episodes: episodes per learning-curve evaluation.
        final_episodes: episodes of the final evaluation of every agent.
        seeds: default number of seeds.
        induction_iterations: MCMC iterations of the grammar induction.
    """

    name: str
    ppo_steps: dict[str, int]
    eval_every: dict[str, int]
    curve_episodes: int
    final_episodes: int
    seeds: int
    induction_iterations: int = 400


# ci: sized for <= 20 minutes on a 2-core machine (~40 ms per primitive step on one core).
BUDGETS = {
    "ci": Budget(
        "ci",
        ppo_steps={"tictactoe": 3072, "toolbox": 2048},
        eval_every={"tictactoe": 512, "toolbox": 1024},
        curve_episodes=10,
        final_episodes=20,
        seeds=1,
    ),
    "full": Budget(
        "full",
        ppo_steps={"tictactoe": 10_240, "toolbox": 20_480},
        eval_every={"tictactoe": 512, "toolbox": 2048},
        curve_episodes=20,
        final_episodes=100,
        seeds=3,
    ),
}


@dataclass(frozen=True, slots=True)
class Job:
    """One cell of the grid; everything a worker process needs, as plain values."""

    task: str
    env_id: str
    agent: str
    seed: int
    grammar_text: str
    n_demos: int
    induction_s: float
    language: tuple[tuple[str, ...], ...]
    ppo_steps: int
    eval_every: int
    curve_episodes: int
    final_episodes: int
    out_dir: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)


def run_job(job: Job) -> dict[str, Any]:
    """Obtain and evaluate one agent; the row of the per-run table plus its learning curve."""
    import gymnasium as gym
    import numpy as np

    import envs  # noqa: F401  (registers the MPGrammar IDs in worker processes)
    from agents.evaluation import evaluate_agent
    from agents.gating import configure_torch
    from agents.pcfg_policy import PCFGPolicy
    from agents.training import EVAL_SEED_OFFSET, train_gating
    from grammar.text import parse_grammar

    configure_torch()
    cpu_started = time.process_time()
    grammar = parse_grammar(job.grammar_text, f"<induced grammar {job.task} seed {job.seed}>")
    env = gym.make(job.env_id, **job.env_kwargs)
    eval_seed = 2 * EVAL_SEED_OFFSET + 1000 * job.seed
    run_dir = Path(job.out_dir) / "runs" / f"{job.task}-{job.agent}-seed{job.seed}"
    curve: list[dict[str, float]] = []
    steps_to_90: int | None = None
    if job.agent == "pcfg":
        policy = PCFGPolicy(
            grammar, env.get_wrapper_attr("primitive_names"), rng=np.random.default_rng(job.seed)
        )
        policy.save(run_dir / "agent")
        agent: Any = policy
        env_steps = physics_steps = 0
        wall_clock = job.induction_s
        demos = job.n_demos
    else:
        trained = train_gating(
            job.agent,
            job.env_id,
            job.ppo_steps,
            job.seed,
            run_dir,
            grammar=grammar if job.agent == "grammar-ppo" else None,
            eval_every=job.eval_every,
            eval_episodes=job.curve_episodes,
            language=job.language,
            tensorboard=False,
            env_kwargs=job.env_kwargs,
        )
        agent = trained.agent
        env_steps, physics_steps = trained.env_steps, trained.physics_steps
        wall_clock = trained.wall_clock_s
        curve = list(trained.curve)
        steps_to_90 = trained.steps_to_threshold
        demos = job.n_demos if job.agent == "grammar-ppo" else 0
    result = evaluate_agent(agent, env, job.final_episodes, eval_seed, language=job.language)
    env.close()
    return {
        "agent": job.agent,
        "task": job.task,
        "seed": job.seed,
        "demonstrations": demos,
        "env_steps": env_steps,
        "physics_steps": physics_steps,
        "wall_clock_s": wall_clock,
        "steps_to_90": steps_to_90,
        "cpu_s": round(time.process_time() - cpu_started, 1),
        "curve": curve,
        **{f"eval_{key}": value for key, value in result.to_dict().items()},
    }


def induce_for_task(task: TaskSpec, seed: int, iterations: int) -> tuple[str, float]:
    """The grammar induced from the task's demonstrations (text format) and the seconds taken."""
    from agents.induction import induce_from_demonstrations
    from grammar.text import format_grammar

    started = time.perf_counter()
    grammar = induce_from_demonstrations(task.name, task.demonstrations(), seed, iterations)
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
) -> list[Job]:
    jobs = []
    for task in tasks:
        for seed in seeds:
            grammar_text, induction_s = induce_for_task(task, seed, budget.induction_iterations)
            progress(f"induced {task.name} grammar, seed {seed}, in {induction_s:.1f} s")
            grammar_dir = out_dir / "grammars"
            grammar_dir.mkdir(parents=True, exist_ok=True)
            (grammar_dir / f"{task.name}-seed{seed}.pcfg").write_text(grammar_text)
            for agent in agents:
                jobs.append(
                    Job(
                        task=task.name,
                        env_id=task.env_id,
                        agent=agent,
                        seed=seed,
                        grammar_text=grammar_text,
                        n_demos=task.n_demos,
                        induction_s=induction_s,
                        language=tuple(task.language),
                        ppo_steps=budget.ppo_steps[task.name],
                        eval_every=budget.eval_every[task.name],
                        curve_episodes=budget.curve_episodes,
                        final_episodes=budget.final_episodes,
                        out_dir=str(out_dir),
                        env_kwargs=dict(env_kwargs or {}),
                    )
                )
    # The longest jobs first, so that the pool is not left waiting on one straggler.
    return sorted(jobs, key=lambda j: (j.agent == "pcfg", -j.ppo_steps * len(j.language[0])))


def run_jobs(
    jobs: Sequence[Job],
    workers: int,
    ray_address: str | None,
    progress: Callable[[str], None],
    runner: Callable[[Job], dict[str, Any]] = run_job,
) -> list[dict[str, Any]]:
    """Run the jobs in a process pool (``workers`` > 1), in this process, or on Ray.

    A job that raises does not stop the others: its row carries ``error`` (the exception's
    type and message) and the report lists it as failed.
    """
    done: list[dict[str, Any]] = []

    def report(job: Job, row: dict[str, Any] | None, error: BaseException | None) -> None:
        if row is None:
            row = {"agent": job.agent, "task": job.task, "seed": job.seed}
            row["error"] = f"{type(error).__name__}: {error}"
            status = f"FAILED ({row['error']})"
        else:
            status = f"success {row['eval_success_rate']:.2f}"
        done.append(row)
        progress(f"[{len(done)}/{len(jobs)}] {job.task} {job.agent} seed {job.seed}: {status}")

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
    jobs: Sequence[Job], address: str, runner: Callable[[Job], dict[str, Any]]
) -> list[tuple[dict[str, Any] | None, BaseException | None]]:
    try:
        import ray
    except ImportError:
        raise AgentError(
            'Ray is not installed: pip install "mpgrammar[ray]" (or drop --ray)'
        ) from None
    if not ray.is_initialized():
        try:
            ray.init(address=None if address == "local" else address)
        except ConnectionError as error:
            raise AgentError(f"--ray {address}: no Ray cluster there ({error})") from None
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
    tasks: Sequence[str] = tuple(TASKS),
    agents: Sequence[str] = AGENTS,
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
        tasks: task names (keys of ``agents.tasks.TASKS``).
        agents: a subset of ``AGENTS``.
        task_specs: explicit tasks instead of ``tasks`` (tests use symbolic envs).
        progress: called with one line per finished step.
        env_kwargs: passed to ``gym.make`` for every env.
    """
    from agents.report import write_report

    if isinstance(budget, str) and budget not in BUDGETS:
        raise AgentError(f"unknown budget {budget!r} (choose from {', '.join(BUDGETS)})")
    unknown = [a for a in agents if a not in AGENTS]
    if unknown:
        raise AgentError(f"unknown agent {unknown[0]!r} (choose from {', '.join(AGENTS)})")
    started = time.perf_counter()
    spec = BUDGETS[budget] if isinstance(budget, str) else budget
    specs = list(task_specs) if task_specs is not None else [get_task(t) for t in tasks]
    if task_specs is not None:
        spec = _with_defaults(spec, specs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seed_list = list(range(seeds if seeds is not None else spec.seeds))
    jobs = build_jobs(spec, seed_list, specs, agents, out, progress, env_kwargs)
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


def _with_defaults(budget: Budget, specs: Sequence[TaskSpec]) -> Budget:
    """The budget extended to tasks it has no entry for (their values: the first task's)."""
    first_steps = next(iter(budget.ppo_steps.values()))
    first_every = next(iter(budget.eval_every.values()))
    return replace(
        budget,
        ppo_steps={s.name: budget.ppo_steps.get(s.name, first_steps) for s in specs},
        eval_every={s.name: budget.eval_every.get(s.name, first_every) for s in specs},
    )


def budget_summary(name: str) -> dict[str, Any]:
    return asdict(BUDGETS[name])
