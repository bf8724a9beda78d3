"""The studies' settings tables: keyed by registered tasks, an entry for every task a study runs,
a budget or an agent added by the table alone, and a malformed table named with its file and
key."""

from __future__ import annotations

from pathlib import Path

import pytest

from agents.registry import agent_names
from envs.registry import task_names, tasks
from experiments.benchmarks import object_offset
from experiments.studies.compare.check import expected_cells
from experiments.studies.compare.settings import (
    SETTINGS_FILE,
    compare_settings,
    read_compare_settings,
)
from experiments.studies.errors import StudyError
from experiments.studies.generalization.settings import generalization_settings
from experiments.studies.settings import read_settings
from experiments.studies.twins.tuning import tuning_settings

#: Every per-task table of a study (or benchmark): its keys.
TABLES = {
    "compare [tasks]": set(compare_settings().tasks),
    "twins [tuned]": set(tuning_settings().tuned),
    "object_offset RECORDING_DEMOS": set(object_offset.RECORDING_DEMOS),
}


@pytest.mark.parametrize("table", sorted(TABLES))
def test_every_key_names_a_registered_task(table: str) -> None:
    assert TABLES[table] and TABLES[table] <= set(task_names())


def test_every_task_a_study_runs_has_its_entry() -> None:
    compare = compare_settings()
    # compare runs every agent on every task, at every budget
    for task in task_names():
        assert set(compare.tasks[task]) == set(compare.budgets), task
    # every PPO training in a twin takes its task's tuned setting
    assert {name for name, spec in tasks().items() if spec.twin_env_id} <= set(
        tuning_settings().tuned
    )
    assert set(object_offset.TASKS) <= set(object_offset.RECORDING_DEMOS)
    kinds = set(agent_names())
    for name, budgets in compare.tasks.items():
        for budget in budgets.values():
            assert set(budget.agents) <= kinds, name
    settings = generalization_settings()
    assert set(settings.rollout_agents) <= kinds
    assert {series.agent for series in settings.v1_table.series} <= kinds


def test_the_cli_offers_the_settings_budgets_and_tasks() -> None:
    from experiments.cli import build_parser

    args = build_parser().parse_args(["compare"])
    assert args.tasks == list(compare_settings().compared_tasks())
    assert args.budget in compare_settings().budgets


def test_a_budget_and_an_agent_are_added_by_the_settings_alone(tmp_path: Path) -> None:
    text = SETTINGS_FILE.read_text()
    text += (
        "\n[budgets.nightly]\ncurve_episodes = 5\nfinal_episodes = 50\nseeds = 2\n"
        '\n[tasks.kitchen.nightly]\nppo_steps = 512\neval_every = 256\nagents = ["pcfg", "bc"]\n'
    )
    path = tmp_path / "settings.toml"
    path.write_text(text)
    settings = read_compare_settings(path)
    assert settings.for_task(settings.budget("nightly"), "kitchen").final_episodes == 50
    cells = expected_cells("nightly", ["kitchen"], settings)
    assert cells == {("pcfg", "kitchen"), ("bc", "kitchen")}


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("[tasks.kitchen.ci]", "[tasks.chess.ci]"), "'chess' is not a task"),
        (
            ("ppo_steps = 3072", "ppo_step = 3072"),
            r"tictactoe.ci\]: unknown key 'ppo_step'",
        ),
        (("ppo_steps = 3072", 'ppo_steps = "many"'), "ppo_steps = 'many' is not of type int"),
        (("seeds = 1\n", ""), r"\[budgets.ci\]: missing key 'seeds'"),
        (("bar = 0.85", "bar = [0.85]"), r"bar = \(0.85,\) is not of type float"),
        (('checked_agent = "pcfg"', "checked_agent = 1"), "checked_agent must name an agent"),
        (("[tasks.kitchen.full]", "[tasks.kitchen.weekly]"), "no budget 'weekly'"),
        (("[budgets.full]", "[budgets.full"), "not a settings file"),
    ],
)
def test_a_malformed_table_is_named(tmp_path: Path, edit: tuple[str, str], message: str) -> None:
    text = SETTINGS_FILE.read_text()
    assert edit[0] in text
    path = tmp_path / "settings.toml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(StudyError, match=message):
        read_compare_settings(path)


def test_a_missing_settings_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(StudyError, match="nothing.toml: cannot read the study's settings"):
        read_settings(tmp_path / "nothing.toml")
