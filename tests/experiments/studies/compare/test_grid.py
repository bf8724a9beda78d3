"""The comparison grid: every row, the PCFG agent's success, the files; Ray as a job runner."""

from __future__ import annotations

import csv
import importlib.util
from dataclasses import replace

import pytest

from agents.registry import AGENT_KINDS, agent_names
from envs.registry import get_task
from experiments.studies.compare.grid import Job, compare
from experiments.studies.compare.settings import compare_settings
from experiments.studies.jobs import run_jobs

AGENTS = agent_names()

SYMBOLIC = [
    replace(get_task("tictactoe"), env_id="MPGrammarTest/SymbolicTicTacToe-v0"),
    replace(get_task("toolbox"), env_id="MPGrammarTest/SymbolicToolbox-v0"),
]
# The ci budget cut for the tests: the PCFG's 200 checked episodes per task run in CI's own
# `compare --budget ci`, not here (they made this test 8.6 minutes).
TINY = replace(
    compare_settings().budget("ci"),
    ppo_steps=128,
    eval_every=128,
    curve_episodes=3,
    final_episodes=20,
    checked_episodes=20,
)


def _check_report(result, tasks, agents) -> None:
    rows = {(row["agent"], row["task"]) for row in result.rows}
    assert rows == {(agent, task) for agent in agents for task in tasks}
    for row in result.rows:
        if row["agent"] == "pcfg":
            assert row["success_rate"] >= 0.95, row
            assert row["env_steps"] == 0 and row["demonstrations"] in (16, 3)
        elif AGENT_KINDS[row["agent"]].trainable:
            assert row["env_steps"] >= 128
        assert f"| {row['agent']} | {row['task']} |" in result.markdown
        # Every row is charged the shipped library's recording, and the total counts it once.
        library = get_task(row["task"]).library_recording()
        assert (row["library_demonstrations"], row["library_physics_steps"]) == library
        assert row["total_physics_steps"] == library[1] + row["physics_steps"]
        if AGENT_KINDS[row["agent"]].uses_demonstrations:
            assert row["demonstration_physics_steps"] > 0
    curves = [f"curves_{task}.png" for task in tasks]
    for name in ("comparison.md", "comparison.csv", "runs.csv", "learning_curves.png", *curves):
        assert (result.out_dir / name).stat().st_size > 0
    with (result.out_dir / "comparison.csv").open() as handle:
        assert len(list(csv.DictReader(handle))) == len(tasks) * len(agents)


def test_compare_on_symbolic_tasks(tmp_path):
    result = compare(TINY, seeds=1, out_dir=tmp_path, workers=1, task_specs=SYMBOLIC)
    _check_report(result, ("tictactoe", "toolbox"), AGENTS)
    assert len(result.thresholds) == 2 * 3
    grammar_rows = [r for r in result.rows if r["agent"] == "grammar-ppo"]
    assert all(r["success_rate"] >= 0.95 for r in grammar_rows)  # the mask leaves valid orders


@pytest.mark.slow
def test_compare_ci_on_the_real_envs(tmp_path):
    # The ci budget's grid, agents and evaluation on the registered MuJoCo tasks; the PPO
    # training budget is cut to 128 steps here (the full `compare --budget ci` runs in CI).
    result = compare(TINY, seeds=1, out_dir=tmp_path, workers=2, tasks=("tictactoe", "toolbox"))
    _check_report(result, ("tictactoe", "toolbox"), AGENTS)


@pytest.mark.slow
def test_compare_ci_on_the_kitchen(tmp_path):
    # The kitchen's ci agents, its demonstrations recorded in physics and cut per subtask; the
    # training and the episodes cut so that it runs in a few minutes.
    from experiments.studies.compare.check import check_comparison, expected_cells

    budget = replace(TINY, checked_episodes=6)
    result = compare(budget, seeds=1, out_dir=tmp_path, workers=2, tasks=("kitchen",))
    assert {(r["agent"], r["task"]) for r in result.rows} == expected_cells("ci", ["kitchen"])
    assert not [p for p in check_comparison(result.rows, "ci", ["kitchen"]) if "missing" in p]
    for row in result.rows:
        assert row["library_demonstrations"] == 40 and row["library_physics_steps"] > 0
        if row["agent"] in ("pcfg", "replay", "ngram"):
            assert (row["demonstrations"], row["demonstration_sequences"]) == (3, 12)
            # Separate recordings from the library's: the total adds them.
            total = row["library_physics_steps"] + row["demonstration_physics_steps"]
            assert row["total_physics_steps"] == total
    assert {r["agent"] for r in result.rows} == set(
        compare_settings().tasks["kitchen"]["ci"].agents
    )
    assert (tmp_path / "curves_kitchen.png").stat().st_size > 0


@pytest.mark.slow
def test_compare_ci_on_the_v1_tasks(tmp_path):
    # The v1 tasks' ci agents on their shipped pools of demonstrations recorded in random
    # situations; training and episodes cut (the full ci budget runs in CI).
    from experiments.studies.compare.check import check_comparison, expected_cells

    v1 = ("tictactoe-v1", "toolbox-v1")
    settings = compare_settings()
    settings = replace(
        settings,
        tasks={
            **settings.tasks,
            **{
                name: {"ci": replace(settings.task_budget(name, "ci"), final_episodes=3)}
                for name in v1
            },
        },
    )
    budget = replace(TINY, ppo_steps=32, eval_every=32, checked_episodes=4)
    result = compare(budget, seeds=1, out_dir=tmp_path, workers=2, tasks=v1, settings=settings)
    assert {(r["agent"], r["task"]) for r in result.rows} == expected_cells("ci", v1)
    assert not [p for p in check_comparison(result.rows, "ci", v1) if "missing" in p]
    for row in result.rows:
        compared = get_task(row["task"]).compared_demonstrations()
        assert row["episodes"] == (4 if row["agent"] == "pcfg" else 3)
        if AGENT_KINDS[row["agent"]].uses_demonstrations:
            assert row["demonstrations"] == 16
            assert row["demonstration_physics_steps"] == compared.physics_steps > 0
        else:
            assert row["demonstrations"] == 0 and row["env_steps"] >= 32
        library = get_task(row["task"]).library_recording()
        assert (row["library_demonstrations"], row["library_physics_steps"]) == library
        assert library[0] in (200, 24) and library[1] > 0
        own = row["demonstration_physics_steps"]  # not the library's: the total adds them
        assert row["total_physics_steps"] == library[1] + own + row["physics_steps"]


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is not installed")
def test_compare_on_a_local_ray(tmp_path):
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        budget = replace(TINY, final_episodes=10)
        result = compare(
            budget,
            seeds=1,
            out_dir=tmp_path,
            ray_address="auto",
            tasks=("tictactoe",),
            agents=("pcfg", "ppo"),
        )
    finally:
        ray.shutdown()
    rows = {(row["agent"], row["task"]) for row in result.rows}
    assert rows == {("pcfg", "tictactoe"), ("ppo", "tictactoe")}
    assert next(r for r in result.rows if r["agent"] == "pcfg")["success_rate"] >= 0.9


def _runner(job):
    if job.agent == "ppo":
        raise RuntimeError("boom")
    return {"agent": job.agent, "task": job.task, "seed": job.seed, "eval_success_rate": 1.0}


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_job_is_reported_not_fatal(workers):
    jobs = [
        Job(
            "tictactoe", "X-v0", agent, 0, "S -> a", (("a",),) * 16, 0.0, (("a",),), 1, 1, 1, 1, "."
        )
        for agent in ("pcfg", "ppo", "maskable-ppo")
    ]
    messages: list[str] = []
    rows = run_jobs(jobs, workers, None, messages.append, runner=_runner)
    assert sorted(r["agent"] for r in rows) == ["maskable-ppo", "pcfg", "ppo"]
    failed = [r for r in rows if "error" in r]
    assert [r["agent"] for r in failed] == ["ppo"] and "boom" in failed[0]["error"]
    assert any("FAILED" in m for m in messages)
