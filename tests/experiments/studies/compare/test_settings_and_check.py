"""The comparison's settings and CI's check: per-task budgets, the agents compared, the bars
(issue 13 item 4, issue 14's kitchen), and the table's cost columns."""

from __future__ import annotations

from dataclasses import replace

import pytest

from agents.evaluation import wilson_interval
from agents.registry import agent_names
from experiments.studies.compare.check import check_comparison, expected_cells
from experiments.studies.compare.report import aggregate, markdown_table
from experiments.studies.compare.settings import TaskBudget, compare_settings
from experiments.studies.errors import StudyError

SETTINGS = compare_settings()
CHECKED_AGENT = SETTINGS.checked_agent
KITCHEN_CI_AGENTS = SETTINGS.tasks["kitchen"]["ci"].agents
V1_TASKS = ("tictactoe-v1", "toolbox-v1")


# --- the budgets and CI's check ------------------------------------------------------------


def test_the_kitchen_is_compared_with_its_ci_agents():
    assert "kitchen" in SETTINGS.compared_tasks()
    cells = expected_cells("ci")
    assert {a for a, t in cells if t == "kitchen"} == set(KITCHEN_CI_AGENTS)
    assert {a for a, t in cells if t == "toolbox"} == set(agent_names())
    assert set(V1_TASKS) <= set(SETTINGS.compared_tasks())
    assert {a for a, t in cells if t == "tictactoe-v1"} == {
        "pcfg",
        "replay",
        "ngram",
        "maskable-ppo",
    }
    assert {a for a, t in cells if t == "toolbox-v1"} == {"pcfg", "replay", "ngram"}
    assert {a for a, t in expected_cells("full") if t in V1_TASKS} == set(agent_names())
    assert set(KITCHEN_CI_AGENTS) <= set(agent_names()) and CHECKED_AGENT in KITCHEN_CI_AGENTS


@pytest.mark.parametrize("task", SETTINGS.compared_tasks())
def test_a_few_pcfg_failures_do_not_fail_the_ci_check(task):
    # The checked episodes leave room below the bar: 5% of them may fail (the PCFG measures
    # 97-100% on the v0 and v1 tasks at the ci budget; see the README's compare section).
    budget = SETTINGS.for_task(SETTINGS.budget("ci"), task)
    n = int(budget.checked_episodes or 0)
    assert n >= 40
    if task != "kitchen":  # the kitchen's bar is lower (its PCFG measures ~80%)
        assert wilson_interval(n - n // 20, n)[0] >= budget.bar


def test_budget_for_task_fills_every_field():
    ci = SETTINGS.budget("ci")
    kitchen = SETTINGS.for_task(ci, "kitchen")
    own = SETTINGS.task_budget("kitchen", "ci")
    assert kitchen.final_episodes == own.final_episodes and kitchen.agents == KITCHEN_CI_AGENTS
    assert kitchen.checked_episodes == own.checked_episodes
    toolbox = SETTINGS.for_task(ci, "toolbox")
    assert toolbox.final_episodes == ci.final_episodes and toolbox.checked_episodes == 200
    assert toolbox.curve_episodes == ci.curve_episodes
    overridden = replace(ci, ppo_steps=8, eval_every=4, checked_episodes=5)
    tiny = SETTINGS.for_task(overridden, "toolbox")
    assert (tiny.ppo_steps, tiny.eval_every, tiny.checked_episodes) == (8, 4, 5)
    bare = replace(SETTINGS, tasks={})
    assert bare.for_task(overridden, "toolbox").ppo_steps == 8
    with pytest.raises(StudyError, match="task 'toolbox' has no budget 'ci'"):
        bare.for_task(ci, "toolbox")
    with pytest.raises(StudyError, match="unknown budget 'huge'"):
        SETTINGS.budget("huge")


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
    budget = SETTINGS.for_task(SETTINGS.budget("ci"), task)
    n, bar = budget.checked_episodes, budget.bar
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
    assert TaskBudget(1, 1).agents == ()
    assert {a for a, t in expected_cells("ci", ["tictactoe"])} == set(agent_names())
