"""The twin-tuning study: one run per setting of the grid, the best setting, the tuned table
every task with a twin has its entry in, and the ``twin-train`` / ``twin-tune`` commands (tiny
budgets: these check the plumbing; the README's figures come from the full runs)."""

from __future__ import annotations

import csv
import json
from types import SimpleNamespace

import pytest

from agents.gating import DEFAULT_PPO_KWARGS
from envs.registry import tasks
from experiments.cli import main
from experiments.studies.errors import StudyError
from experiments.studies.twins.tuning import (
    best_setting,
    read_tuning_settings,
    tune_in_twin,
    tuned_ppo_kwargs,
    tuned_ppo_kwargs_for_env,
    tuning_settings,
)

TINY = {"n_steps": 32, "batch_size": 32, "n_epochs": 1}


def test_tuning_writes_one_row_per_setting_and_picks_the_fastest(tmp_path) -> None:
    grid = [TINY, {**TINY, "learning_rate": 1e-3}]
    runs = tune_in_twin("tictactoe", "ppo", 64, 0, tmp_path, grid, eval_every=64, eval_episodes=2)
    with (tmp_path / "tuning.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [row["setting"] for row in rows] == ["0", "1"]
    assert rows[1]["learning_rate"] == "0.001"
    assert len(runs) == 2 and (tmp_path / "1" / "summary.json").is_file()


def test_best_setting_prefers_fewest_decisions_then_final_success() -> None:
    def run(reached, success):
        return SimpleNamespace(decisions_to_90=reached, twin=SimpleNamespace(success_rate=success))

    assert best_setting([run(None, 0.5), run(8192, 0.9), run(4096, 0.95)]) == 2
    assert best_setting([run(None, 0.2), run(None, 0.6)]) == 1
    assert best_setting([run(4096, 0.9), run(4096, 0.9)]) == 0
    with pytest.raises(StudyError):
        best_setting([])


def test_tuned_settings_cover_the_tasks_with_a_twin() -> None:
    # Tuned once per task in its twin: every v0 task; the v1 tasks (not tuned) take the v0
    # tasks' common setting, with which every v1 twin run in docs/twin/ reached 90%.
    settings = tuning_settings()
    with_twin = {name for name, spec in tasks().items() if spec.twin_env_id}
    assert set(settings.tuned) == with_twin
    assert tuned_ppo_kwargs("tictactoe-v1") == tuned_ppo_kwargs("tictactoe")
    assert tuned_ppo_kwargs("toolbox-v1") == tuned_ppo_kwargs("toolbox")
    for task in with_twin:
        tuned = tuned_ppo_kwargs(task)
        assert set(tuned) <= set(DEFAULT_PPO_KWARGS) and tuned in settings.grid
    assert tuned_ppo_kwargs(None) == {} == tuned_ppo_kwargs("no-such-task")
    twin = tasks()["kitchen"].twin_env_id
    assert tuned_ppo_kwargs_for_env(twin) == tuned_ppo_kwargs("kitchen") != {}
    assert tuned_ppo_kwargs_for_env("MPGrammarTest/SymbolicTicTacToe-v0") == {}


def test_the_shipped_grid_is_the_documented_one() -> None:
    # setting 3 is the defaults' own rollout and minibatch; 0-2 the large rollout
    grid = tuning_settings().grid
    assert len(grid) == 4 and {s["n_steps"] for s in grid[:3]} == {2048}
    assert {key: grid[3][key] for key in grid[3]} == {
        key: DEFAULT_PPO_KWARGS[key] for key in grid[3]
    }
    assert dict(grid[1]) == {
        "n_steps": 2048,
        "batch_size": 256,
        "learning_rate": 1e-3,
        "ent_coef": 0.01,
    }


def test_a_bad_tuning_table_is_named(tmp_path) -> None:
    path = tmp_path / "settings.toml"
    path.write_text("grid = [{ n_steps = 64 }]\n[tuned]\ntictactoe = 1\n")
    with pytest.raises(StudyError, match="tictactoe = 1 is not a setting of the grid"):
        read_tuning_settings(path)
    path.write_text("grid = [{ n_step = 64 }]\n")
    with pytest.raises(StudyError, match="'n_step' is not a PPO setting"):
        read_tuning_settings(path)
    path.write_text("grid = [{ n_steps = 64 }]\n[tuned]\nchess = 0\n")
    with pytest.raises(StudyError, match="'chess' is not a task"):
        read_tuning_settings(path)


def test_twin_train_command(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["twin-train", "tictactoe", "--agent", "ppo", "--steps", "64", "--out", str(out)]
    argv += ["--eval-every", "64", "--eval-episodes", "2", "--no-progress"]
    argv += ["--set", "n_steps=16", "--set", "batch_size=16", "--set", "n_epochs=1"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "decisions to 90%" in printed
    assert (out / "learning_curve.png").stat().st_size > 0
    ppo = json.loads((out / "summary.json").read_text())["ppo_kwargs"]
    assert ppo["n_steps"] == 16
    assert ppo["learning_rate"] == tuned_ppo_kwargs("tictactoe")["learning_rate"]  # the default
    assert main([*argv[:-2], "--set", "n_epochs"]) == 2  # not KEY=VALUE: a usage error
