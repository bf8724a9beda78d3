"""mpgrammar.limits and mpgrammar.files: limits, strict JSON, atomic writes, whole-line logs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from itertools import combinations
from pathlib import Path

import pytest

from grammar.errors import GrammarError
from mpgrammar.files import LineLog, atomic_write, json_depth, parse_json, read_bytes
from mpgrammar.limits import (
    LIMITS,
    MAX_DEMO_LENGTH,
    MAX_FILE_BYTES,
    MAX_JSON_DEPTH,
    LimitError,
    induction_symbols,
)


def test_every_limit_has_its_own_variable_and_a_positive_default():
    assert len({limit.variable for limit in LIMITS}) == len(LIMITS)
    assert all(
        limit.variable.startswith("MPGRAMMAR_MAX_") and limit.default > 0 for limit in LIMITS
    )


def test_a_limit_is_raised_by_its_variable_and_a_bad_value_is_an_error(monkeypatch):
    assert MAX_DEMO_LENGTH.value == MAX_DEMO_LENGTH.default
    monkeypatch.setenv("MPGRAMMAR_MAX_DEMO_LENGTH", "5_000")
    assert MAX_DEMO_LENGTH.value == 5000
    MAX_DEMO_LENGTH.check(5000, "x", "demonstration")
    with pytest.raises(LimitError, match=r"^x:3: demonstration of 5001 primitives exceeds the "):
        MAX_DEMO_LENGTH.check(5001, "x:3", "demonstration")
    for bad in ("0", "-4", "many"):
        monkeypatch.setenv("MPGRAMMAR_MAX_DEMO_LENGTH", bad)
        with pytest.raises(LimitError, match="MPGRAMMAR_MAX_DEMO_LENGTH must be a positive"):
            _ = MAX_DEMO_LENGTH.value


@pytest.mark.parametrize("length", range(0, 13))
def test_induction_symbols_counts_every_subsequence_of_length_two_or_more(length):
    # Oracle: enumerate the (begin, end) cut points and add up the lengths.
    brute = sum(end - begin for begin, end in combinations(range(length + 1), 2) if end - begin > 1)
    assert induction_symbols([length]) == brute
    assert induction_symbols([length, length]) == 2 * brute


def test_json_depth_against_explicit_nesting():
    assert json_depth(3) == 0 and json_depth([]) == 1 and json_depth({}) == 1
    for depth in range(1, 40):
        value: object = 0
        for level in range(depth):
            value = [value] if level % 2 else {"k": value}
        assert json_depth(value) == depth
    assert json_depth([1, [2, [3]], {"a": []}]) == 3


def test_parse_json_is_strict_and_bounded(monkeypatch):
    assert parse_json('{"a": [1, 2.5, "x"]}', "f.json", GrammarError) == {"a": [1, 2.5, "x"]}
    for text, message in [
        ("{", r"^f.json:1: invalid JSON"),
        ('{"p": NaN}', "NaN is not a JSON number"),
        ('{"p": -Infinity}', "-Infinity is not a JSON number"),
        ("1" * 5000, "an integer of 5000 digits"),
    ]:
        with pytest.raises(GrammarError, match=message):
            parse_json(text, "f.json", GrammarError)
    with pytest.raises(LimitError, match="MPGRAMMAR_MAX_JSON_DEPTH"):
        parse_json("[" * 33 + "]" * 33, "f.json", GrammarError)
    parse_json("[" * 32 + "]" * 32, "f.json", GrammarError)
    with pytest.raises(LimitError, match="nested more than"):  # the parser's recursion limit
        parse_json("[" * 100_000 + "]" * 100_000, "f.json", GrammarError)
    monkeypatch.setenv(MAX_JSON_DEPTH.variable, "40")
    parse_json("[" * 40 + "]" * 40, "f.json", GrammarError)


def test_read_bytes_checks_the_size_before_reading(tmp_path, monkeypatch):
    path = tmp_path / "g.pcfg"
    path.write_bytes(b"x" * 100)
    assert read_bytes(path, "grammar", GrammarError) == b"x" * 100
    monkeypatch.setenv(MAX_FILE_BYTES.variable, "99")
    with pytest.raises(LimitError, match=r"g.pcfg: grammar file of 100 bytes exceeds the limit"):
        read_bytes(path, "grammar", GrammarError)
    with pytest.raises(GrammarError, match=r"cannot read grammar \(No such file"):
        read_bytes(tmp_path / "missing", "grammar", GrammarError)
    with pytest.raises(GrammarError, match=r"cannot read grammar \(Is a directory"):
        read_bytes(tmp_path, "grammar", GrammarError)


def test_atomic_write_replaces_or_leaves_the_old_file(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old")
    with atomic_write(path, GrammarError) as out:
        out.write("new")
    assert path.read_text() == "new"
    assert oct(path.stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    with pytest.raises(RuntimeError), atomic_write(path, GrammarError) as out:
        out.write("half")
        raise RuntimeError("interrupted")
    assert path.read_text() == "new" and sorted(os.listdir(tmp_path)) == ["out.txt"]
    missing = tmp_path / "nodir" / "x"
    with pytest.raises(GrammarError, match=r"nodir/x: cannot write file \(No such file"):  # noqa: SIM117
        with atomic_write(missing, GrammarError):
            pass


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# A full disk, simulated by RLIMIT_FSIZE (writes past it fail with EFBIG once SIGXFSZ is ignored).
_FULL_DISK = textwrap.dedent(
    """
    import resource, signal, sys
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (1000, 1000))
    from grammar.errors import GrammarError
    from mpgrammar.files import LineLog, write_text_atomic
    target = sys.argv[1]
    try:
        if sys.argv[2] == "log":
            log = LineLog(target, GrammarError, "trace")
            for i in range(1000):
                log.write_line('{"iteration": %d, "padding": "%s"}' % (i, "x" * (i % 37)))
        else:
            write_text_atomic(target, "y" * 5000, GrammarError, "grammar")
    except GrammarError as error:
        print(error)
    """
)


def _on_full_disk(target: Path, what: str) -> str:
    done = subprocess.run(
        [sys.executable, "-c", _FULL_DISK, str(target), what],
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout.strip()


def test_a_failed_atomic_write_names_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "best.pcfg"
    target.write_text("START -> a [1.0]\n")
    message = _on_full_disk(target, "text")
    assert message == f"{target}: cannot write grammar (File too large)"
    assert target.read_text() == "START -> a [1.0]\n"
    assert sorted(os.listdir(tmp_path)) == ["best.pcfg"]


def test_a_log_on_a_full_disk_keeps_whole_lines(tmp_path):
    target = tmp_path / "trace.jsonl"
    message = _on_full_disk(target, "log")
    data = target.read_bytes()
    lines = data.decode().splitlines()
    assert data.endswith(b"\n") and 0 < len(lines) < 1000
    assert [json.loads(line)["iteration"] for line in lines] == list(range(len(lines)))
    assert message == (
        f"{target}: cannot write trace (File too large); it keeps its first {len(lines)} complete "
        "lines"
    )


def test_line_log_appends_lines(tmp_path):
    with LineLog(tmp_path / "t.jsonl", GrammarError) as log:
        log.write_line("a")
        log.write_line("b\n")
    assert (tmp_path / "t.jsonl").read_text() == "a\nb\n" and log.lines == 2
