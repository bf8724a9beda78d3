"""``mpgrammar train | evaluate | compare``: user mistakes are one line and exit status 2."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from experiments.cli import main

GRAMMAR = str(
    Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data" / "tictactoe_fig4b.pcfg"
)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["evaluate", "--agent", "ppo", "--env", "X-v0"], "needs --model DIR"),
        (["evaluate", "--agent", "pcfg", "--env", "X-v0"], "needs --grammar FILE"),
        (
            ["train", "--agent", "grammar-ppo", "--env", "X-v0", "--steps", "1", "--out", "o"],
            "needs --grammar FILE",
        ),
        (["compare", "--tasks", "chess"], "unknown task 'chess'"),
    ],
)
def test_user_errors(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_pcfg_agent_with_a_missing_grammar_file(capsys, tmp_path):
    argv = ["evaluate", "--agent", "pcfg", "--env", "MPGrammar/TicTacToeTurn-v0", "--grammar"]
    argv.append(str(tmp_path / "no"))
    assert main(argv) == 2
    assert "cannot read grammar" in capsys.readouterr().err


def test_unknown_env_id(capsys):
    argv = ["evaluate", "--agent", "pcfg", "--env", "Nope-v0", "--grammar", GRAMMAR]
    assert main(argv) == 2
    assert "Nope" in capsys.readouterr().err


def _train_in_twin(out, *extra):
    """``train`` of grammar-masked PPO in the tic-tac-toe twin (no physics): its mask alone is
        the task's language, so every evaluation succeeds; 2 envs, a rollout of 32 per env (the
    task's settings fitted to 512 steps would give 64)."""
    argv = ["train", "--agent", "grammar-ppo", "--env", "MPGrammar/TicTacToeTurnSymbolic-v0"]
    argv += ["--grammar", GRAMMAR, "--steps", "512", "--n-envs", "2", "--vec-env", "dummy"]
    argv += ["--set", "n_steps=32", "--set", "batch_size=32"]
    argv += ["--eval-every", "128", "--eval-episodes", "4"]
    argv += ["--out", str(out), "--no-progress", *extra]
    assert main(argv) == 0
    with (out / "learning_curve.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    return [(int(r["env_steps"]), float(r["success_rate"])) for r in rows]


def test_train_with_several_envs_settings_and_stop(capsys, tmp_path):
    """``train --n-envs --set --stop``: the rollout is the one set, and with ``--stop`` training
    ends at the first evaluation after the start with success >= 0.9, without it at the budget."""
    import json

    curve = _train_in_twin(tmp_path / "full")
    assert [s for s, _ in curve] == [0, 128, 256, 384, 512]
    assert all(rate == 1.0 for _, rate in curve)
    assert ": 512 env steps" in capsys.readouterr().out
    stopped = _train_in_twin(tmp_path / "stopped", "--stop")
    assert stopped == [(0, 1.0), (128, 1.0)]  # the evaluation at 0 precedes any training
    assert ": 128 env steps" in capsys.readouterr().out
    model = json.loads((tmp_path / "stopped" / "agent" / "agent.json").read_text())
    assert (model["ppo"]["n_steps"], model["ppo"]["batch_size"]) == (32, 32)


def test_train_rejects_a_malformed_setting(capsys):
    argv = ["train", "--agent", "ppo", "--env", "E", "--steps", "9", "--out", "o", "--set", "x"]
    assert main(argv) == 2
    assert "argument --set: 'x' is not KEY=VALUE" in capsys.readouterr().err
