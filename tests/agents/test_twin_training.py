"""PPO in the physics-free twins: the run's files, stopping at 90%, the physics evaluation, and
the PPO settings a training takes (a task's, fitted to the budget; tiny budgets: these check the
plumbing, the README's figures come from the full runs)."""

from __future__ import annotations

import csv
import json

import pytest

import agents.training
from agents.errors import AgentError
from agents.gating import DEFAULT_PPO_KWARGS
from agents.ppo_settings import fitted_ppo_kwargs
from agents.training import CURVE_FIELDS
from agents.twin_training import physics_env_for_twin_policy, train_in_twin

TINY = {"n_steps": 32, "batch_size": 32, "n_epochs": 1}
#: A task's settings as the twin-tuning study gives them (its grid's setting 1).
TUNED = {"n_steps": 2048, "batch_size": 256, "learning_rate": 1e-3, "ent_coef": 0.01}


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
        ppo_defaults=TUNED,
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
    assert summary["ppo_kwargs"]["learning_rate"] == TUNED["learning_rate"]  # the task's, kept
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


def test_unknown_kind_and_a_task_without_a_twin_are_refused(tmp_path, monkeypatch) -> None:
    from dataclasses import replace

    import agents.twin_training
    from envs.registry import get_task

    with pytest.raises(AgentError, match="not 'grammar-ppo'"):
        train_in_twin("tictactoe", "grammar-ppo", 64, 0, tmp_path)
    bare = replace(get_task("tictactoe"), name="bare", twin_entry_point="")
    monkeypatch.setattr(agents.twin_training, "get_task", lambda name: bare)
    with pytest.raises(AgentError, match="task 'bare' has no physics-free twin"):
        train_in_twin("bare", "ppo", 64, 0, tmp_path)


def test_physics_env_for_a_twin_policy_zeroes_the_physical_entries() -> None:
    env = physics_env_for_twin_policy("tictactoe")
    obs, _ = env.reset(seed=0)
    layout = env.unwrapped.layout
    assert not obs[layout["arm_qpos"]].any() and not obs[layout["stone_near_pose"]].any()
    assert obs[layout["gripper_command"]][0] > 0  # open, as the twin shows it
    env.close()


def test_a_short_budget_gets_a_shorter_rollout() -> None:
    assert fitted_ppo_kwargs() == DEFAULT_PPO_KWARGS == fitted_ppo_kwargs(None, 10**6)
    assert fitted_ppo_kwargs(TUNED) == {**DEFAULT_PPO_KWARGS, **TUNED}
    long = fitted_ppo_kwargs(TUNED, 10**6)
    assert long["n_steps"] == TUNED["n_steps"]
    short = fitted_ppo_kwargs(TUNED, 3072)  # compare's ci budget: at least 10 updates
    assert short["n_steps"] == 256 and short["batch_size"] == 256
    tiny = fitted_ppo_kwargs(TUNED, 100)  # never below the defaults' rollout of 128
    assert (tiny["n_steps"], tiny["batch_size"]) == (128, 128)


def test_training_takes_the_ppo_defaults_it_is_given(tmp_path) -> None:
    from agents.training import train_gating

    def trained(out, ppo_defaults):
        return train_gating(
            "ppo",
            "MPGrammar/TicTacToeTurnSymbolic-v0",
            8,
            0,
            out,
            eval_every=8,
            eval_episodes=1,
            tensorboard=False,
            ppo_kwargs={"n_steps": 8, "batch_size": 8, "n_epochs": 1},
            ppo_defaults=ppo_defaults,
        ).agent.model

    model = trained(tmp_path / "tuned", {**TUNED, "ent_coef": 0.05})
    assert (model.learning_rate, model.ent_coef) == (1e-3, 0.05)
    model = trained(tmp_path / "defaults", None)
    assert model.learning_rate == DEFAULT_PPO_KWARGS["learning_rate"]
    assert model.ent_coef == DEFAULT_PPO_KWARGS["ent_coef"]
