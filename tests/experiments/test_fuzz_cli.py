"""Fuzzing the readers and the command line: any input gives exit 0 or exit 2 (one line), never a
traceback, within a memory cap (issue 15, item 6); and the issue's reproducers, one by one.

The memory cap is checked with ``tracemalloc`` around each run (Python's and numpy's allocations):
at most ``MEMORY_CAP`` bytes at peak. The 760 KB DEMOS file of the issue runs in a subprocess
under ``RLIMIT_AS``. ``next`` may also exit 1 (a prefix no sentence starts with: not an error).
``MPGRAMMAR_FUZZ_EXAMPLES=N`` runs N examples per fuzz test instead of the few that keep
``make test`` fast.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experiments.cli import main
from grammar.demos import format_demos, parse_numbered_demos
from grammar.model import Grammar
from grammar.text import grammar_from_json, parse_grammar
from mpgrammar.errors import MPGrammarError

TICTACTOE_DATA = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data"
GRAMMAR_TEXT = (TICTACTOE_DATA / "tictactoe_fig4b.pcfg").read_text()
DEMOS_TEXT = (TICTACTOE_DATA / "tictactoe.demos").read_text()
MEMORY_CAP = 64 << 20
EXAMPLES = int(os.environ.get("MPGRAMMAR_FUZZ_EXAMPLES", "30"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _capped(run):  # noqa: ANN001, ANN202
    """``run()``'s result, asserting that its allocations stayed under ``MEMORY_CAP``."""
    tracemalloc.start()
    try:
        result = run()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < MEMORY_CAP, f"peak {peak} bytes"
    return result


# -- inputs: mutations of valid files, so that they get past the first line ------------------

_tokens = st.sampled_from(
    ["START", "MOVE", "->", "|", "[", "]", "#", "[0.5]", "[1e400]", "[nan]", "[-0]", "a", "b",
     "pick_near", "home", "\ufeff", "\t", "\n", " ", "\\", '"', "{", "}", ":", ",", "\x00",
     "\u2028", "\x85", "é", "->->", "[0.3] | a [0.7]"]
)  # fmt: skip


@st.composite
def mutated(draw: st.DrawFn, base: str) -> str:
    """``base`` with a few random cuts, insertions and deletions."""
    text = base
    for _ in range(draw(st.integers(0, 4))):
        position = draw(st.integers(0, len(text)))
        action = draw(st.sampled_from(["insert", "delete", "cut"]))
        if action == "insert":
            text = text[:position] + draw(_tokens) + text[position:]
        elif action == "delete":
            text = text[:position] + text[position + draw(st.integers(1, 8)) :]
        else:
            text = text[:position]
    return text


_json_scalars = (
    st.none()
    | st.booleans()
    | st.integers(-(10**3), 10**3)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=5)
)
_json_values = st.recursive(
    _json_scalars,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=12,
)


@st.composite
def json_grammars(draw: st.DrawFn) -> object:
    """Valid-looking JSON grammars with random fields replaced by random values."""
    good = {"start": "S", "rules": [{"lhs": "S", "productions": [{"rhs": ["a"], "prob": 1.0}]}]}
    data = json.loads(json.dumps(good))
    for _ in range(draw(st.integers(0, 3))):
        target = draw(
            st.sampled_from(["start", "rules", "rule", "lhs", "productions", "rhs", "prob", "top"])
        )
        value = draw(_json_values)
        rule = data["rules"][0] if isinstance(data.get("rules"), list) and data["rules"] else None
        if target in ("start", "rules"):
            data[target] = value
        elif target == "top":
            data = value
            break
        elif isinstance(rule, dict) and target == "rule":
            data["rules"][0] = value
        elif isinstance(rule, dict) and target in ("lhs", "productions"):
            rule[target] = value
        elif isinstance(rule, dict) and isinstance(rule.get("productions"), list):
            productions = rule["productions"]
            if productions and isinstance(productions[0], dict):
                productions[0][target] = value
    return data


# -- the readers -------------------------------------------------------------------------------


def _read_or_refuse(read, written_back) -> None:  # noqa: ANN001
    """``read()`` either raises a one-line user error or returns what ``written_back`` checks."""
    try:
        value = _capped(read)
    except MPGrammarError as error:
        assert "\n" not in str(error)
        return
    written_back(value)


def _grammar_round_trips(grammar: Grammar) -> None:
    assert parse_grammar(str(grammar)) == grammar


def _demos_round_trip(numbered: list[tuple[int, tuple[str, ...]]]) -> None:
    demos = [demo for _, demo in numbered]
    assert [demo for _, demo in parse_numbered_demos(format_demos(demos))] == demos


@FUZZ
@given(mutated(GRAMMAR_TEXT) | st.text(max_size=80))
def test_the_text_reader_accepts_or_raises_a_user_error(text):
    _read_or_refuse(lambda: parse_grammar(text, "g.pcfg"), _grammar_round_trips)


@FUZZ
@given(json_grammars())
def test_the_json_reader_accepts_or_raises_a_user_error(data):
    _read_or_refuse(lambda: grammar_from_json(data, "g.json"), _grammar_round_trips)


@FUZZ
@given(mutated(DEMOS_TEXT) | st.text(max_size=80))
def test_the_demos_reader_accepts_or_raises_a_user_error(text):
    _read_or_refuse(lambda: parse_numbered_demos(text, "d.demos"), _demos_round_trip)


# -- the command line --------------------------------------------------------------------------


def _run(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str, str]:
    status = _capped(lambda: main(argv))
    out, err = capsys.readouterr()
    return status, out, err


def _check(status: int, err: str, command: str) -> None:
    assert "Traceback" not in err
    allowed = {0, 2} | ({1} if command == "next" else set())
    assert status in allowed, (status, err)
    if status == 2:
        assert err.count("\n") == 1 and err.startswith("mpgrammar"), err


@FUZZ
@given(
    command=st.sampled_from(["parse", "next", "sample", "fit", "score", "induce"]),
    grammar=mutated(GRAMMAR_TEXT) | json_grammars().map(json.dumps),
    suffix=st.sampled_from([".pcfg", ".json"]),
    demos=mutated(DEMOS_TEXT),
    number=st.sampled_from(["0", "1", "3", "-1", "x", "1e3", "4294967296"]),
    sequence=st.sampled_from(["", "pick_near close", "home home", "a", "START", "é"]),
)
def test_the_command_line_gives_exit_0_or_one_line_and_exit_2(
    tmp_path, capsys, command, grammar, suffix, demos, number, sequence
):
    grammar_path = tmp_path / f"g{suffix}"
    grammar_path.write_text(grammar, encoding="utf-8", errors="surrogatepass")
    demos_path = tmp_path / "d.demos"
    demos_path.write_text(demos, encoding="utf-8")
    argv = {
        "parse": ["parse", str(grammar_path), "--seq", sequence, "--json"],
        "next": ["next", str(grammar_path), "--prefix", sequence],
        "sample": ["sample", str(grammar_path), "-n", number, "--seed", number],
        "fit": ["fit", str(grammar_path), str(demos_path), "--max-rounds", number],
        "score": ["score", str(grammar_path), str(demos_path), "--json"],
        "induce": ["induce", str(demos_path), "--iterations", "2", "--seed", number],
    }[command]
    if command == "induce":
        argv.append("--no-progress")
    status, _, err = _run(capsys, argv)
    _check(status, err, command)


@settings(FUZZ, max_examples=max(1, EXAMPLES // 3))
@given(
    key=st.sampled_from(["header", "state_std_floor", "0/weight_mean", "extra"]),
    value=st.sampled_from(
        [np.array("x"), np.array('{"format": 1}'), np.array([1, 2]), np.array(["a"]), np.array(1.5)]
    ),
    cut=st.none() | st.integers(0, 5000),
)
def test_library_files_give_exit_0_or_one_line_and_exit_2(tmp_path, capsys, key, value, cut):
    shipped = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data" / "library.npz"
    with np.load(shipped, allow_pickle=False) as data:
        arrays = {name: np.array(data[name]) for name in data.files}
    arrays[key] = value
    path = tmp_path / "lib.npz"
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)
    if cut is not None:
        path.write_bytes(path.read_bytes()[:cut])
    status, _, err = _run(capsys, ["library", str(path)])
    _check(status, err, "library")


# -- the issue's reproducers -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["induce", "{demos}", "--seed", "-1"], "argument --seed: must be an integer from 0"),
        (["sample", "{grammar}", "--seed", "-1"], "argument --seed: must be an integer from 0"),
        (["evaluate", "--agent", "pcfg", "--env", "E", "--seed", "-1"], "argument --seed"),
        (["evaluate", "--agent", "pcfg", "--env", "E", "--episodes", "0"], "--episodes: must"),
        (["evaluate", "--agent", "pcfg", "--env", "E", "--episodes", "-1"], "--episodes: must"),
        (["compare", "--seeds", "0"], "argument --seeds: must be a positive integer, got 0"),
        (["train", "--agent", "ppo", "--env", "E", "--steps", "0", "--out", "o"], "--steps"),
        (["train", "--agent", "ppo", "--env", "E", "--steps", "-1", "--out", "o"], "--steps"),
        (
            ["train", "--agent", "ppo", "--env", "E", "--steps", "9", "--out", "o"]
            + ["--eval-every", "0"],
            "argument --eval-every: must be a positive integer, got 0",
        ),
        (["parse", "{file:dup.pcfg}", "--seq", "a"], "production a is listed twice"),
        (["parse", "{file:deep.json}", "--seq", "a"], "MPGRAMMAR_MAX_JSON_DEPTH"),
        (["parse", "{file:digits.json}", "--seq", "a"], "an integer of 5000 digits"),
        (["parse", "{file:rhs.json}", "--seq", "a"], "rhs: expected a list of symbols, got 'abc'"),
        (["parse", "{file:true.json}", "--seq", "a"], ".prob: expected a number, got True"),
        (["parse", "{file:one.json}", "--seq", "a"], ".prob: expected a number, got '1'"),
        (["fit", "{file:space.json}", "{demos}"], "bad symbol 'a b'"),
        (["parse", "{file:arrow.json}", "--seq", "a"], "bad symbol 'a->b'"),
    ],
)
def test_the_reproducers_of_issue_15_exit_2_with_one_line(tmp_path, capsys, argv, message):
    files = {
        "dup.pcfg": "START -> a [0.3] | a [0.7]\n",
        "deep.json": "[" * 100_000 + "]" * 100_000,
        "digits.json": '{"start": "S", "rules": [{"lhs": "S", "productions": [{"rhs": ["a"], '
        '"prob": ' + "1" * 5000 + "}]}]}",
        "rhs.json": json.dumps(_one_production(rhs="abc")),
        "true.json": json.dumps(_one_production(prob=True)),
        "one.json": json.dumps(_one_production(prob="1")),
        "space.json": json.dumps(_one_production(rhs=["a b"])),
        "arrow.json": json.dumps(_one_production(rhs=["a->b"])),
    }
    values = {
        "{demos}": str(TICTACTOE_DATA / "tictactoe.demos"),
        "{grammar}": str(TICTACTOE_DATA / "x.pcfg"),
    }
    for name, text in files.items():
        (tmp_path / name).write_text(text)
        values[f"{{file:{name}}}"] = str(tmp_path / name)
    status, out, err = _run(capsys, [values.get(a, a) for a in argv])
    assert status == 2 and out == "" and err.count("\n") == 1 and message in err, err


def _one_production(rhs: object = ("a",), prob: object = 1.0) -> dict:
    rhs = list(rhs) if isinstance(rhs, tuple) else rhs
    return {"start": "S", "rules": [{"lhs": "S", "productions": [{"rhs": rhs, "prob": prob}]}]}


def test_a_byte_order_mark_is_no_terminal(tmp_path, capsys):
    demos = tmp_path / "bom.demos"
    demos.write_text("\ufeff" + DEMOS_TEXT, encoding="utf-8")
    with_bom = _run(capsys, ["induce", str(demos), "--iterations", "30", "--no-progress"])
    plain = [
        "induce",
        str(TICTACTOE_DATA / "tictactoe.demos"),
        "--iterations",
        "30",
        "--no-progress",
    ]
    assert with_bom == _run(capsys, plain) and "\ufeff" not in with_bom[1]


def _memory_cap() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))


def test_the_760_kb_demos_file_is_refused_at_once_within_1_gb(tmp_path):
    rng = np.random.default_rng(0)
    line = " ".join(f"t{k}" for k in rng.integers(0, 50, 200_000))
    demos = tmp_path / "long.demos"
    demos.write_text(line + "\n")
    assert 700_000 < demos.stat().st_size < 800_000
    done = subprocess.run(
        [sys.executable, "-m", "experiments.cli", "induce", str(demos), "--iterations", "20"],
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=_memory_cap,
        env={**os.environ, "MPGRAMMAR_MAX_DEMO_LENGTH": "1000000"},  # then the induction limit
    )
    assert done.returncode == 2 and done.stdout == "", done.stderr
    assert done.stderr.count("\n") == 1 and "MPGRAMMAR_MAX_INDUCTION_SYMBOLS" in done.stderr


def test_sample_streams_and_a_closed_pipe_exits_141_quietly():
    command = [
        sys.executable,
        "-m",
        "experiments.cli",
        "sample",
        str(TICTACTOE_DATA / "tictactoe_fig4b.pcfg"),
    ]
    process = subprocess.Popen(
        [*command, "-n", "100000000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert process.stdout is not None and process.stdout.readline().strip()  # long before the end
    process.stdout.close()  # the reader goes away, as `head` does
    assert process.wait(timeout=60) == 141
    assert process.stderr is not None and process.stderr.read() == b""
