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
