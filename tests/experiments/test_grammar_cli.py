"""``mpgrammar parse | next | sample | fit | bench``: outputs and error paths."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from experiments.cli import main
from grammar.demos import read_demos
from grammar.inside_outside import inside_outside
from grammar.text import parse_grammar, read_grammar

TICTACTOE_DATA = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data"
TICTACTOE = str(TICTACTOE_DATA / "tictactoe_fig4b.pcfg")
SENTENCE = "pick_near close place_left open home"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_parse_json(capsys):
    status, out, _ = run(capsys, "parse", TICTACTOE, "--seq", SENTENCE, "--json")
    report = json.loads(out)
    assert status == 0
    assert report["parses"] == 1
    assert report["log_inside"] == pytest.approx(math.log(0.4 * 0.47))
    assert report["log_average"] == pytest.approx(report["log_inside"])
    assert report["viterbi"]["log_prob"] == pytest.approx(report["log_inside"])
    assert report["viterbi"]["tree"] == (
        "(START (MOVE pick_near (TO (LEFT close place_left open) home)))"
    )


def test_parse_outside_the_language(capsys):
    status, out, _ = run(capsys, "parse", TICTACTOE, "--seq", "pick_near home", "--json")
    assert status == 0
    assert json.loads(out) == {
        "log_inside": None,
        "log_average": None,
        "parses": 0,
        "viterbi": None,
    }
    status, out, _ = run(capsys, "parse", TICTACTOE, "--seq", "pick_near home")
    assert status == 0 and "not in the language" in out


def test_parse_readable_report(capsys):
    status, out, _ = run(capsys, "parse", TICTACTOE, "--seq", SENTENCE)
    assert status == 0 and "parses:      1" in out and "(START (MOVE" in out


def test_parse_says_how_many_parses_have_probability_above_zero(capsys, tmp_path):
    grammar = tmp_path / "zero.pcfg"
    grammar.write_text("S -> A b [1.0] | B b [0.0]\nA -> a\nB -> a\n", encoding="utf-8")
    status, out, _ = run(capsys, "parse", str(grammar), "--seq", "a b")
    assert status == 0 and "parses:      2  (1 of probability > 0)" in out
    assert "log average: 0" in out  # log(1 / 1): the probability-0 tree is not counted


def test_next_json_and_empty_prefix(capsys):
    status, out, _ = run(capsys, "next", TICTACTOE, "--prefix", "pick_near close", "--json")
    distribution = json.loads(out)["distribution"]
    assert status == 0
    assert distribution["place_left"] == pytest.approx(0.47)
    assert distribution["place_right"] == pytest.approx(0.53)
    assert math.fsum(distribution.values()) == pytest.approx(1.0)
    status, out, _ = run(capsys, "next", TICTACTOE, "--prefix", "", "--json")
    distribution = json.loads(out)["distribution"]
    assert distribution["pick_far"] == pytest.approx(0.6) and distribution["<end>"] == 0.0
    status, out, _ = run(capsys, "next", TICTACTOE, "--prefix", SENTENCE)
    assert status == 0 and out.strip() == "1.000000  <end>"


def test_next_impossible_prefix_exits_1(capsys):
    status, out, err = run(capsys, "next", TICTACTOE, "--prefix", "home", "--json")
    assert status == 1 and out == ""
    assert err.count("\n") == 1 and "no sentence of the language starts with 'home'" in err


def test_an_inconsistent_grammar_gets_one_warning_line(capsys, tmp_path):
    grammar = tmp_path / "catalan.pcfg"
    grammar.write_text("S -> S S [0.6] | a [0.4]\n", encoding="utf-8")
    status, out, err = run(capsys, "next", str(grammar), "--prefix", "a", "--json")
    assert status == 0
    # P(a) / P(finite sentence starting with a) = 0.4 / (2/3)
    assert json.loads(out)["distribution"]["<end>"] == pytest.approx(0.6)
    assert err.count("\n") == 1
    assert err.startswith("mpgrammar next: warning: inconsistent grammar")
    assert "probability 0.666667 of 1" in err
    status, out, err = run(capsys, "sample", str(grammar), "-n", "50", "--seed", "1")
    assert status == 0 and len(out.splitlines()) == 50
    assert err.count("\n") == 1 and err.startswith("mpgrammar sample: warning:")
    status, _, err = run(capsys, "next", TICTACTOE, "--prefix", "")
    assert status == 0 and err == ""


def test_sample_is_reproducible(capsys):
    _, first, _ = run(capsys, "sample", TICTACTOE, "-n", "5", "--seed", "3")
    _, again, _ = run(capsys, "sample", TICTACTOE, "-n", "5", "--seed", "3")
    lines = first.splitlines()
    assert first == again and len(lines) == 5
    assert all(len(line.split()) == 5 for line in lines)


def test_fit_prints_the_reestimated_grammar(capsys):
    demos = str(TICTACTOE_DATA / "tictactoe.demos")
    status, out, err = run(capsys, "fit", TICTACTOE, demos, "--max-rounds", "3")
    assert status == 0 and "inside-outside" in err
    expected = inside_outside(read_grammar(TICTACTOE), read_demos(demos), max_rounds=3)
    assert parse_grammar(out) == expected.grammar


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["parse", "missing.pcfg", "--seq", "a"], "missing.pcfg: cannot read grammar"),
        (["parse", TICTACTOE, "--seq", "pik_near close"], "--seq: symbol 'pik_near'"),
        (["parse", TICTACTOE, "--seq", "MOVE"], "'MOVE' at position 1 is a nonterminal"),
        (
            ["next", TICTACTOE, "--prefix", "pick_near nope"],
            "--prefix: symbol 'nope' at position 2",
        ),
        (["sample", TICTACTOE, "-n", "-1"], "argument -n: must be a non-negative integer, got -1"),
        (["fit", TICTACTOE, "missing.demos"], "missing.demos: cannot read demonstrations"),
    ],
)
def test_user_mistakes_exit_2_with_one_line(capsys, argv, message):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_malformed_files_name_file_and_line(capsys, tmp_path):
    grammar = tmp_path / "bad.pcfg"
    grammar.write_text("S -> a [0.5] | b [0.4]\n", encoding="utf-8")
    status, _, err = run(capsys, "parse", str(grammar), "--seq", "a")
    assert status == 2 and f"{grammar}:1: rule S: probabilities sum to 0.9" in err
    grammar.write_text("# header\nS -> a b\n  nonsense\n", encoding="utf-8")
    status, _, err = run(capsys, "sample", str(grammar))
    assert status == 2 and f"{grammar}:3: expected 'LHS -> production'" in err
    demos = tmp_path / "d.demos"
    demos.write_text("# two demos\npick_near close place_left open home\npick_near clse\n")
    status, _, err = run(capsys, "fit", TICTACTOE, str(demos))
    assert status == 2 and f"{demos}:3: unknown primitive 'clse'" in err
    demos.write_text("pick_near close place_left open home\n\npick_near home\n")
    status, _, err = run(capsys, "fit", TICTACTOE, str(demos))
    assert status == 2 and f"{demos}:3: not in the language" in err


def test_draw_writes_the_viterbi_tree(capsys, tmp_path):
    out_path = tmp_path / "tree.png"
    status, out, err = run(capsys, "draw", TICTACTOE, "--seq", SENTENCE, "--out", str(out_path))
    assert status == 0 and err == ""
    assert out.strip() == (
        f"{out_path}: (START (MOVE pick_near (TO (LEFT close place_left open) home)))"
    )
    assert out_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["tree.png"]


@pytest.mark.parametrize(
    ("grammar_text", "seq", "folder", "message"),
    [
        (None, "pick_near home", "", "--seq: 'pick_near home' is not in the language of"),
        (None, "pik_near close", "", "--seq: symbol 'pik_near' at position 1 is not a terminal"),
        (None, "", "", "--seq: '(empty)' is not in the language"),
        ("", SENTENCE, "", "g.pcfg: cannot read grammar"),
        ("S -> a b [0.0] | c [1.0]\n", "a b", "", "only parse trees of probability 0"),
        (None, SENTENCE, "missing", "cannot write"),
    ],
)
def test_draw_mistakes_exit_2_with_one_line(capsys, tmp_path, grammar_text, seq, folder, message):
    grammar = tmp_path / "g.pcfg"  # "": a missing file; None: the tic-tac-toe grammar
    if grammar_text:
        grammar.write_text(grammar_text, encoding="utf-8")
    out_path = tmp_path / folder / "tree.png"
    where = TICTACTOE if grammar_text is None else str(grammar)
    status, out, err = run(capsys, "draw", where, "--seq", seq, "--out", str(out_path))
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    assert not out_path.exists()


def test_draw_refuses_an_unknown_image_type_before_parsing(capsys, tmp_path):
    assert main(["draw", TICTACTOE, "--seq", SENTENCE, "--out", str(tmp_path / "tree.txt")]) == 2
    _, err = capsys.readouterr()
    assert "is not an image file name (" in err and ".png" in err and "Traceback" not in err


def test_no_traceback_in_a_real_process(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "experiments.cli", "parse", str(tmp_path / "x.pcfg"), "--seq", "a"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr


def test_bench_lists_the_parser_benchmark():
    from experiments.commands.bench_commands import BENCHMARKS

    assert "parser" in BENCHMARKS and callable(BENCHMARKS["parser"])


@pytest.mark.parametrize("command", ["parse", "fit", "induce", "follow"])
def test_a_binary_file_is_a_user_error(capsys, tmp_path, command):
    binary = tmp_path / "binary.txt"
    binary.write_bytes(b"S -> a\n\xff\xfe\n")
    argv = {
        "parse": ["parse", str(binary), "--seq", "a"],
        "fit": ["fit", TICTACTOE, str(binary)],
        "induce": ["induce", str(binary), "--iterations", "1", "--no-progress"],
        "follow": [
            "induce",
            str(TICTACTOE_DATA / "tictactoe.demos"),
            "--follow",
            str(binary),
            "--iterations",
            "1",
            "--no-progress",
        ],
    }[command]
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and f"{binary}:2: cannot read " in err
    assert "not UTF-8 text (byte 0xff)" in err
