"""PPO in the physics-free twins: the run's files, stopping at 90%, the physics evaluation, the
tuning table, the tuned settings and the ``twin-train`` / ``twin-tune`` commands (tiny budgets:
these check the plumbing, the README's figures come from the full runs)."""

from __future__ import annotations

import csv
import json
from types import SimpleNamespace

import pytest

import agents.training
from agents.errors import AgentError
from agents.gating import DEFAULT_PPO_KWARGS
from agents.ppo_settings import TUNED_PPO_KWARGS, TUNING_GRID, task_ppo_kwargs
from agents.training import CURVE_FIELDS
from agents.twin_training import (
    best_setting,
    physics_env_for_twin_policy,
    train_in_twin,
    tune_in_twin,
)
from envs.registry import tasks
from experiments.cli import main

TINY = {"n_steps": 32, "batch_size": 32, "n_epochs": 1}


def test_run_writes_curve_summary_and_agent_and_evaluates_in_physics(tmp_path) -> None:
    run = train_in_twin(
        "tictactoe",
        "maskable-ppo",
        steps=256,
        seed=0,
        out_dir=tmp_path,
        eval_every=128,
        eval_episodes=4,
        ppo_kwargs=TINY,
        physics_episodes=1,
        n_envs=2,
    )
    with (tmp_path / "learning_curve.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == CURVE_FIELDS
    assert [int(r["env_steps"]) for r in rows] == [0, 128, 256]
    assert all(float(r["physics_steps"]) == 0 for r in rows)  # the twin runs no physics
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["task"] == "tictactoe" and summary["budget"] == 256
    assert summary["env_steps"] == run.env_steps == 256
    assert summary["ppo_kwargs"]["n_steps"] == 32  # over both envs
    assert run.training.agent.model.n_steps == 16  # per env
    assert run.physics is not None and run.physics.episodes == 1
    assert run.physics.physics_steps > 0  # the evaluation ran in MuJoCo
    assert summary["physics"]["episodes"] == 1
    assert (tmp_path / "agent" / "agent.json").is_file()


def test_training_stops_at_the_threshold(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(agents.training, "SUCCESS_THRESHOLD", 0.0)  # any evaluation reaches it
    run = train_in_twin(
        "toolbox", "ppo", 4096, 0, tmp_path, eval_every=64, eval_episodes=2, ppo_kwargs=TINY
    )
    assert run.decisions_to_90 == 0  # the evaluation before training already "reached" it
    assert run.env_steps < 4096  # and training stopped at the first evaluation after it


def test_unknown_kind_and_task_are_refused(tmp_path) -> None:
    with pytest.raises(AgentError, match="not 'grammar-ppo'"):
        train_in_twin("tictactoe", "grammar-ppo", 64, 0, tmp_path)


def test_physics_env_for_a_twin_policy_zeroes_the_physical_entries() -> None:
    env = physics_env_for_twin_policy("tictactoe")
    obs, _ = env.reset(seed=0)
    layout = env.unwrapped.layout
    assert not obs[layout["arm_qpos"]].any() and not obs[layout["stone_near_pose"]].any()
    assert obs[layout["gripper_command"]][0] > 0  # open, as the twin shows it
    env.close()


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
    with pytest.raises(AgentError):
        best_setting([])


def test_tuned_settings_cover_the_tasks_and_override_the_defaults() -> None:
    # Tuned once per task in its twin: every v0 task; the v1 tasks (not tuned) take the v0
    # tasks' common setting, with which every v1 twin run in docs/twin/ reached 90%.
    with_twin = {name for name, spec in tasks().items() if spec.twin_env_id}
    assert set(TUNED_PPO_KWARGS) == with_twin
    assert TUNED_PPO_KWARGS["tictactoe-v1"] == TUNED_PPO_KWARGS["tictactoe"]
    assert TUNED_PPO_KWARGS["toolbox-v1"] == TUNED_PPO_KWARGS["toolbox"]
    for task, tuned in TUNED_PPO_KWARGS.items():
        assert set(tuned) <= set(DEFAULT_PPO_KWARGS) and tuned in TUNING_GRID
        assert task_ppo_kwargs(task) == {**DEFAULT_PPO_KWARGS, **tuned}
    assert task_ppo_kwargs(None) == DEFAULT_PPO_KWARGS
    assert task_ppo_kwargs("no-such-task") == DEFAULT_PPO_KWARGS


def test_a_short_budget_gets_a_shorter_rollout() -> None:
    long = task_ppo_kwargs("toolbox", 10**6)
    assert long["n_steps"] == TUNED_PPO_KWARGS["toolbox"].get("n_steps", long["n_steps"])
    short = task_ppo_kwargs("toolbox", 3072)  # compare's ci budget: at least 10 updates
    assert short["n_steps"] == min(long["n_steps"], 256)
    assert short["batch_size"] <= short["n_steps"]
    assert task_ppo_kwargs("toolbox", 100)["n_steps"] == min(long["n_steps"], 128)


def test_training_on_a_task_uses_its_tuned_settings(tmp_path) -> None:
    from agents.training import train_gating

    result = train_gating(
        "ppo",
        "MPGrammar/TicTacToeTurnSymbolic-v0",
        8,
        0,
        tmp_path,
        eval_every=8,
        eval_episodes=1,
        tensorboard=False,
        ppo_kwargs={"n_steps": 8, "batch_size": 8, "n_epochs": 1},
    )
    tuned = task_ppo_kwargs("tictactoe")
    assert result.agent.model.learning_rate == tuned["learning_rate"]
    assert result.agent.model.ent_coef == tuned["ent_coef"]


def test_twin_train_command(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["twin-train", "tictactoe", "--agent", "ppo", "--steps", "64", "--out", str(out)]
    argv += ["--eval-every", "64", "--eval-episodes", "2", "--no-progress"]
    argv += ["--set", "n_steps=16", "--set", "batch_size=16", "--set", "n_epochs=1"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "decisions to 90%" in printed
    assert (out / "learning_curve.png").stat().st_size > 0
    assert json.loads((out / "summary.json").read_text())["ppo_kwargs"]["n_steps"] == 16
    assert main([*argv[:-2], "--set", "n_epochs"]) == 2  # not KEY=VALUE: a usage error


def test_learning_curve_plots(tmp_path) -> None:
    from experiments.plots import plot_learning_curve, plot_learning_curves

    rows = [
        dict.fromkeys(CURVE_FIELDS, 0.0),
        {**dict.fromkeys(CURVE_FIELDS, 0.5), "env_steps": 4096.0},
    ]
    single = plot_learning_curve(rows, tmp_path / "one.png", "ppo")
    panels = {"tic-tac-toe": {"ppo": rows, "maskable-ppo": rows}, "toolbox": {"ppo": rows}}
    both = plot_learning_curves(panels, tmp_path / "all.png")
    assert single.read_bytes()[:4] == both.read_bytes()[:4] == b"\x89PNG"
