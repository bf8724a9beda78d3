"""``mpgrammar train | evaluate | compare``: user mistakes are one line and exit status 2."""

from __future__ import annotations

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


def test_train_with_several_envs_settings_and_stop(capsys, tmp_path):
    """``train --n-envs --set --stop`` in a twin (no physics): the rollout is the one set, and
    training ends at the first evaluation with success >= 0.9 or at the budget."""
    import csv
    import json

    out = tmp_path / "run"
    argv = ["train", "--agent", "maskable-ppo", "--env", "MPGrammar/TicTacToeTurnSymbolic-v0"]
    argv += ["--steps", "512", "--n-envs", "2", "--vec-env", "dummy", "--set", "n_steps=64"]
    argv += ["--stop", "--eval-every", "128", "--eval-episodes", "4", "--out", str(out)]
    argv += ["--no-progress"]
    assert main(argv) == 0
    assert "env steps to 90%" in capsys.readouterr().out
    rows = list(csv.DictReader((out / "learning_curve.csv").open()))
    steps = [int(r["env_steps"]) for r in rows]
    assert steps[0] == 0 and steps == sorted(steps) and steps[-1] <= 512
    reached = [s for s, r in zip(steps, rows, strict=True) if float(r["success_rate"]) >= 0.9]
    assert not reached or steps[-1] == reached[0]  # --stop: nothing after the first 90%
    model = json.loads((out / "agent" / "agent.json").read_text())
    assert model["ppo"]["n_steps"] == 64


def test_train_rejects_a_malformed_setting(capsys):
    argv = ["train", "--agent", "ppo", "--env", "E", "--steps", "9", "--out", "o", "--set", "x"]
    assert main(argv) == 2
    assert "argument --set: 'x' is not KEY=VALUE" in capsys.readouterr().err
