"""``mpgrammar generalization``: the table and files of a small run; bad counts and agents are one
line on stderr with status 2."""

import csv

from experiments.cli import main


def test_generalization_command_writes_the_table(tmp_path, capsys):
    argv = ["generalization", "tictactoe", "--demos", "1,2", "--seeds", "1", "--episodes", "0"]
    argv += ["--agents", "replay", "ngram", "--workers", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "| replay | 2 | 1 |" in captured.out and "generalization.csv" in captured.out
    assert "[4/4]" in captured.err
    with (tmp_path / "generalization.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [(r["agent"], r["demos"]) for r in rows] == [
        ("replay", "1"),
        ("replay", "2"),
        ("ngram", "1"),
        ("ngram", "2"),
    ]
    assert all(r["success"] == "" and r["episodes"] == "0" for r in rows)
    assert (tmp_path / "generalization.png").stat().st_size > 0


def test_bad_arguments_are_one_line_and_status_2(tmp_path, capsys):
    out = ["--out", str(tmp_path)]
    assert main(["generalization", "tictactoe", "--demos", "1,x", *out]) == 2
    assert "counts like 1,2,4" in capsys.readouterr().err
    assert main(["generalization", "tictactoe", "--agents", "ppo", *out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "mpgrammar generalization: error: agent 'ppo' is not built from demonstrations alone "
        "(choose from pcfg, replay, ngram, ngram3, alergia, bc, beam)"
    ]
    demos = tmp_path / "one.demos"
    demos.write_text("pick_near close place_left open home\n")
    argv = ["generalization", "tictactoe", "--demos", "1,2", "--demos-file", str(demos), *out]
    assert main(argv) == 2
    assert "2 demonstrations asked for, the DEMOS file holds 1" in capsys.readouterr().err
