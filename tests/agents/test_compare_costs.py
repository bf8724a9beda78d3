"""The comparison's costs, per-task budgets and CI's check (issue 13 item 4, issue 14's kitchen)."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from agents.compare import (
    BUDGETS,
    CHECKED_AGENT,
    check_comparison,
    compared_tasks,
    expected_cells,
)
from agents.evaluation import wilson_interval
from agents.registry import agent_names
from agents.report import aggregate, markdown_table
from envs.errors import EnvError
from envs.kitchen import CI_AGENTS
from envs.recording import Demonstration, physics_steps_since_reset, recording_summary
from envs.registry import (
    ComparisonBudget,
    format_recorded_demos,
    get_task,
    read_recorded_demos,
)
from primitives.library import PrimitiveLibrary

# --- the library's recording ----------------------------------------------------------------


def test_a_library_keeps_its_recording(tmp_path):
    library = PrimitiveLibrary.load(get_task("tictactoe").library_path)
    recording = {"demonstrations": 2, "physics_steps": 7, "physics_steps_per_demonstration": [3, 4]}
    replace(library, recording=recording).save(tmp_path / "with.npz")
    assert PrimitiveLibrary.load(tmp_path / "with.npz").recording == recording
    replace(library, recording={}).save(tmp_path / "without.npz")
    assert PrimitiveLibrary.load(tmp_path / "without.npz").recording == {}


def test_recording_summary_adds_the_demonstrations_physics():
    demos = [
        Demonstration(("a", "b"), np.zeros((3, 8)), np.array([0, 1, 2]), 0.02, physics_steps=n)
        for n in (10, 25)
    ]
    summary = recording_summary(demos, seed=3)
    assert summary["demonstrations"] == 2 and summary["physics_steps"] == 35
    assert summary["physics_steps_per_demonstration"] == [10, 25]
    assert summary["sequences"] == [["a", "b"], ["a", "b"]] and summary["seed"] == 3


def test_physics_steps_since_reset_is_time_over_timestep():
    model = SimpleNamespace(opt=SimpleNamespace(timestep=0.004))
    assert physics_steps_since_reset(model, SimpleNamespace(time=0.0)) == 0
    assert physics_steps_since_reset(model, SimpleNamespace(time=1.2)) == 300


def test_a_recorded_demonstration_counts_its_physics():
    from envs.recording import record_demonstrations

    (demo,) = record_demonstrations("tictactoe", 1, seed=0)
    from envs.executor import CONTROL_STEPS

    # At least the control updates it recorded (a discarded attempt would add more).
    assert demo.physics_steps >= (len(demo.states) - 1) * CONTROL_STEPS > 0


@pytest.mark.parametrize("task", ["tictactoe", "toolbox", "kitchen", "tictactoe-v1", "toolbox-v1"])
def test_the_shipped_libraries_record_their_recording(task):
    spec = get_task(task)
    recording = PrimitiveLibrary.load(spec.library_path).recording
    per_demo = recording["physics_steps_per_demonstration"]
    assert len(per_demo) == recording["demonstrations"] == len(recording["sequences"])
    assert sum(per_demo) == recording["physics_steps"] > 0
    assert spec.library_recording() == (recording["demonstrations"], recording["physics_steps"])


@pytest.mark.parametrize("task", ["tictactoe", "toolbox"])
def test_the_compared_demonstrations_are_the_librarys_first(task):
    spec = get_task(task)
    compared = spec.compared_demonstrations()
    recording = PrimitiveLibrary.load(spec.library_path).recording
    n = spec.n_demos
    assert compared.sequences == tuple(spec.demonstration_sequences(n))
    assert compared.episodes == n and compared.from_library
    assert compared.physics_steps == sum(recording["physics_steps_per_demonstration"][:n])


def test_demonstrations_not_in_the_recording_have_an_unknown_cost(tmp_path):
    spec = get_task("toolbox")
    (tmp_path / "data").mkdir()
    library = PrimitiveLibrary.load(spec.library_path)
    recording = dict(library.recording, sequences=[["home"]] * library.recording["demonstrations"])
    replace(library, recording=recording).save(tmp_path / "data" / "library.npz")
    compared = replace(spec, folder=tmp_path).compared_demonstrations()
    assert compared.physics_steps is None


V1_TASKS = ("tictactoe-v1", "toolbox-v1")


@pytest.mark.parametrize("task", V1_TASKS)
def test_the_v1_tasks_compare_on_their_shipped_pool(task):
    # Recorded in random situations (``data/compare_v1.demos``), not the library's recording.
    spec = get_task(task)
    compared = spec.compared_demonstrations()
    assert compared.episodes == len(compared.sequences) == 16 and not compared.from_library
    assert compared.physics_steps is not None and compared.physics_steps > 16 * 1000
    language = set(spec.language)
    assert all(sequence in language for sequence in compared.sequences)
    assert len(set(compared.sequences)) > 1  # random situations: not one sequence repeated


def test_recorded_demos_read_back_with_their_physics(tmp_path):
    path = tmp_path / "pool.demos"
    path.write_text(format_recorded_demos([("a", "b"), ("c",)], [30, 12], "two demos"))
    pool = read_recorded_demos(path)
    assert (pool.sequences, pool.episodes, pool.physics_steps) == ((("a", "b"), ("c",)), 2, 42)
    path.write_text("# no costs\na b  # physics_steps 30\nc\n")
    assert read_recorded_demos(path).physics_steps is None  # one line's cost unknown
    with pytest.raises(EnvError, match="2 sequences but 1"):
        format_recorded_demos([("a",), ("b",)], [1], "")


# --- the budgets and CI's check ------------------------------------------------------------


def test_the_kitchen_is_compared_with_its_ci_agents():
    assert "kitchen" in compared_tasks()
    cells = expected_cells("ci")
    assert {a for a, t in cells if t == "kitchen"} == set(CI_AGENTS)
    assert {a for a, t in cells if t == "toolbox"} == set(agent_names())
    assert set(V1_TASKS) <= set(compared_tasks())
    assert {a for a, t in cells if t == "tictactoe-v1"} == {
        "pcfg",
        "replay",
        "ngram",
        "maskable-ppo",
    }
    assert {a for a, t in cells if t == "toolbox-v1"} == {"pcfg", "replay", "ngram"}
    assert {a for a, t in expected_cells("full") if t in V1_TASKS} == set(agent_names())
    assert set(CI_AGENTS) <= set(agent_names()) and CHECKED_AGENT in CI_AGENTS


@pytest.mark.parametrize("task", compared_tasks())
def test_a_few_pcfg_failures_do_not_fail_the_ci_check(task):
    # The checked episodes leave room below the bar: 5% of them may fail (the PCFG measures
    # 97-100% on the v0 and v1 tasks at the ci budget; see the README's compare section).
    budget = BUDGETS["ci"].for_task(get_task(task))
    n = int(budget.checked_episodes or 0)
    assert n >= 40
    if task != "kitchen":  # the kitchen's bar is lower (its PCFG measures ~80%)
        assert wilson_interval(n - n // 20, n)[0] >= budget.pcfg_bar


def test_budget_for_task_fills_every_field():
    ci = BUDGETS["ci"]
    kitchen = ci.for_task(get_task("kitchen"))
    own = get_task("kitchen").budget("ci")
    assert kitchen.final_episodes == own.final_episodes and kitchen.agents == CI_AGENTS
    assert kitchen.checked_episodes == own.checked_episodes
    toolbox = ci.for_task(get_task("toolbox"))
    assert toolbox.final_episodes == ci.final_episodes and toolbox.checked_episodes == 200
    assert toolbox.curve_episodes == ci.curve_episodes
    overridden = replace(ci, ppo_steps=8, eval_every=4, checked_episodes=5)
    tiny = overridden.for_task(get_task("toolbox"))
    assert (tiny.ppo_steps, tiny.eval_every, tiny.checked_episodes) == (8, 4, 5)
    bare = replace(get_task("toolbox"), comparison={})
    assert overridden.for_task(bare).ppo_steps == 8


def _rows(successes: dict[str, int], episodes: int = 200) -> list[dict]:
    rows = []
    for agent, task in sorted(expected_cells("ci")):
        n = episodes if agent == CHECKED_AGENT else 10
        won = successes.get(task, n) if agent == CHECKED_AGENT else 0
        rows.append({"agent": agent, "task": task, "successes": str(won), "episodes": str(n)})
    return rows


def test_check_comparison_passes_a_complete_table():
    rows = [
        {**r, "successes": "32", "episodes": "40"}
        if (r["agent"], r["task"]) == ("pcfg", "kitchen")
        else r
        for r in _rows({})
    ]
    assert check_comparison(rows) == []


def test_check_comparison_names_a_missing_row_and_a_low_pcfg():
    rows = _rows({})
    assert "missing rows" in check_comparison(rows[1:])[0]
    low = [
        {**r, "successes": "188"} if (r["agent"], r["task"]) == ("pcfg", "toolbox") else r
        for r in _rows({})
    ]
    (problem,) = check_comparison(low)
    assert "pcfg on toolbox: 188/200" in problem


@pytest.mark.parametrize("task", ["tictactoe", "toolbox"])
def test_the_v0_bar_needs_189_of_200(task):
    # At the PCFG's measured 99-100% this leaves a margin of about ten episodes.
    budget = BUDGETS["ci"].for_task(get_task(task))
    n, bar = budget.checked_episodes, budget.pcfg_bar
    assert n == 200
    assert wilson_interval(189, n)[0] >= bar > wilson_interval(188, n)[0]


# --- the table --------------------------------------------------------------------------------


def _run(agent: str, total: int | None, **extra: object) -> dict:
    return {
        "agent": agent,
        "task": "toolbox",
        "seed": 0,
        "demonstrations": 3 if agent == "pcfg" else 0,
        "demonstration_sequences": 3 if agent == "pcfg" else 0,
        "demonstration_physics_steps": 100 if agent == "pcfg" else 0,
        "library_demonstrations": 6,
        "library_physics_steps": total,
        "total_physics_steps": total,
        "env_steps": 0,
        "physics_steps": 0,
        "wall_clock_s": 1.0,
        "steps_to_90": None,
        "curve": [],
        "eval_episodes": 10,
        "eval_successes": 10,
        "eval_distinct_valid": 3,
        "eval_distinct_successful": 3,
        "eval_language_size": 3,
        "eval_mean_length": 39.0,
        "eval_mean_return": 1.0,
        **extra,
    }


def test_the_table_charges_the_library_to_every_row_and_says_unknown():
    rows = aggregate([_run("pcfg", 5000), _run("ppo", None)])
    table = markdown_table(rows, [])
    assert "| pcfg | toolbox | 3 (100) | 6 (5,000) | 0 | 0 | 5,000 |" in table
    assert "| ppo | toolbox | 0 | 6 (unknown) | 0 | 0 | unknown |" in table
    cut = aggregate([_run("pcfg", 5000, demonstration_sequences=12)])
    assert "3, cut into 12 (100)" in markdown_table(cut, [])


def test_a_task_budget_without_agents_means_every_agent():
    assert ComparisonBudget(1, 1).agents == ()
    assert {a for a, t in expected_cells("ci", ["tictactoe"])} == set(agent_names())
