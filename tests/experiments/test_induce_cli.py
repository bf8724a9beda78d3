"""The induce / score / reproduce commands."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments.cli import main

TICTACTOE_DATA = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data"


def test_induce_prints_grammar_and_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "best.pcfg"
    status = main(
        [
            "induce",
            str(TICTACTOE_DATA / "tictactoe.demos"),
            "--iterations",
            "40",
            "--seed",
            "3",
            "--op-weights",
            "merge=1,split=1,chunk=2,insert=2",
            "--out",
            str(out),
            "--trace",
            str(tmp_path / "t.jsonl"),
            "--no-progress",
        ]
    )
    assert status == 0
    printed = capsys.readouterr().out
    assert printed.startswith("START -> ")
    assert (
        "iterations=40" in printed and "accepted=" in printed and "best_log_posterior=" in printed
    )
    assert out.read_text().startswith("START -> ")
    assert len((tmp_path / "t.jsonl").read_text().splitlines()) == 41


def test_induce_beam(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(
            ["induce", str(TICTACTOE_DATA / "tictactoe.demos"), "--search", "beam", "--no-progress"]
        )
        == 0
    )
    assert "search=beam" in capsys.readouterr().out


def test_score_json(capsys: pytest.CaptureFixture[str]) -> None:
    status = main(
        [
            "score",
            str(TICTACTOE_DATA / "tictactoe_fig4b.pcfg"),
            str(TICTACTOE_DATA / "tictactoe.demos"),
            "--fit",
            "--json",
        ]
    )
    assert status == 0
    values = json.loads(capsys.readouterr().out)
    assert values["log_posterior"] == pytest.approx(values["log_prior"] + values["log_likelihood"])
    # Re-estimated on the demos every turn has probability 1/4 and one parse.
    assert values["log_likelihood"] == pytest.approx(16 * -1.3862943611198906)


def test_reproduce_writes_trace_and_plot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(
        [
            "reproduce",
            "tictactoe",
            "--out",
            str(tmp_path),
            "--iterations",
            "30",
            "--chains",
            "1",
            "--no-progress",
        ]
    )
    assert status == 0
    printed = capsys.readouterr().out
    assert "\u2192" in printed and "(paper: 324/400)" in printed
    assert (tmp_path / "tictactoe.posteriors.png").stat().st_size > 1000
    assert (tmp_path / "tictactoe.trace.jsonl").exists()
    written = json.loads((tmp_path / "tictactoe.summary.json").read_text())
    assert written["continuity_pairs"] == 9  # the shipped library's relation
    assert written["iterations"] == 30 and written["prior"] == "grammar-poisson"
    assert written["temperature"] == {"initial": 0.3, "final": 0.03}


@pytest.mark.parametrize(
    "arguments",
    [["--prior", "nope"], ["--op-weights", "merge=x"], ["--op-weights", "fuse=1"]],
)
def test_user_errors_exit_2(arguments: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    try:
        status = main(
            ["induce", str(TICTACTOE_DATA / "tictactoe.demos"), "--no-progress", *arguments]
        )
    except SystemExit as exit_:  # argparse rejects unknown choices itself
        status = int(exit_.code or 0)
    assert status == 2
    assert "Traceback" not in capsys.readouterr().err


def test_score_outside_the_language(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    demos = tmp_path / "d.demos"
    demos.write_text("pick_near close place_left open home\npick_near close place_left open\n")
    grammar = str(TICTACTOE_DATA / "tictactoe_fig4b.pcfg")
    assert main(["score", grammar, str(demos), "--json"]) == 0
    values = json.loads(capsys.readouterr().out)
    # The prior does not depend on the demonstrations; the likelihood is 0.
    assert values["log_likelihood"] is None and values["log_posterior"] is None
    assert values["log_prior"] == pytest.approx(-4.612070474762277, abs=1e-9)
    # Re-estimating needs every demonstration in the language: a user error naming the line.
    assert main(["score", grammar, str(demos), "--fit", "--json"]) == 2
    assert f"{demos}:2: not in the language" in capsys.readouterr().err


@pytest.mark.parametrize("fit", [[], ["--fit"]])
def test_score_unknown_primitive_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], fit: list[str]
) -> None:
    demos = tmp_path / "d.demos"
    demos.write_text("# one typo\npick_near close place_left open home\npick_near clse\n")
    status = main(
        ["score", str(TICTACTOE_DATA / "tictactoe_fig4b.pcfg"), str(demos), "--json", *fit]
    )
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and f"{demos}:3: unknown primitive 'clse'" in err


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--temperature", "0", "1"], "temperature initial must be positive"),
        (["--temperature", "-1", "0.1"], "temperature initial must be positive"),
        (
            ["--search", "beam", "--beam-width", "0"],
            "--beam-width: must be a positive integer, got 0",
        ),
        (["--min-occurrences", "0"], "argument --min-occurrences: must be a positive integer"),
        (["--chains", "0"], "argument --chains: must be a positive integer, got 0"),
    ],
)
def test_bad_induce_options_exit_2(
    arguments: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(["induce", str(TICTACTOE_DATA / "tictactoe.demos"), "--no-progress", *arguments])
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and message in err


def test_induce_on_a_demonstration_nothing_can_change(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    demos = tmp_path / "d.demos"
    demos.write_text("a b\n")
    assert main(["induce", str(demos), "--iterations", "5", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("START -> A_B [1.0]\nA_B -> a b [1.0]\n")
    assert "iterations=5 accepted=0" in out
    status = main(["induce", str(demos), "--op-weights", "merge=0,split=0,chunk=0,insert=0"])
    assert status == 2 and "every operator weight is 0" in capsys.readouterr().err
