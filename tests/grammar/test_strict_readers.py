"""The grammar and DEMOS readers accept only what they can write back (issue 15, item 4)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar.demos import check_induction_size, parse_numbered_demos, read_demos, write_demos
from grammar.errors import GrammarError
from grammar.induction import InductionSettings, induce
from grammar.model import Grammar
from grammar.text import (
    grammar_from_json,
    grammar_to_json,
    parse_grammar,
    read_grammar,
    symbol_problem,
    write_grammar,
)
from mpgrammar.limits import LimitError

TICTACTOE_DATA = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data"
TOOLBOX_DATA = Path(__file__).resolve().parents[2] / "envs" / "toolbox" / "data"


def _json_grammar(rhs: object = ("a",), prob: object = 1.0, lhs: object = "S", **extra) -> dict:
    production = {"rhs": list(rhs) if isinstance(rhs, tuple) else rhs, "prob": prob}
    return {"start": "S", "rules": [{"lhs": lhs, "productions": [production]}], **extra}


@pytest.mark.parametrize(
    "text",
    ["START -> a [0.3] | a [0.7]", "START -> a [0.5] | a [0.5]", "S -> a | b\nS -> a"],
)
def test_a_production_listed_twice_is_an_error(text):
    with pytest.raises(
        GrammarError, match=r"<grammar>:\d: rule S\w*: production a is listed twice"
    ):
        parse_grammar(text)


def test_a_byte_order_mark_is_dropped(tmp_path):
    plain = (TICTACTOE_DATA / "tictactoe_fig4b.pcfg").read_text()
    path = tmp_path / "bom.pcfg"
    path.write_text("\ufeff" + plain, encoding="utf-8")
    assert read_grammar(path) == parse_grammar(plain)
    demos = tmp_path / "bom.demos"
    demos.write_text("\ufeff" + (TICTACTOE_DATA / "tictactoe.demos").read_text(), encoding="utf-8")
    assert read_demos(demos) == read_demos(TICTACTOE_DATA / "tictactoe.demos")
    assert not any(symbol.startswith("\ufeff") for demo in read_demos(demos) for symbol in demo)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (_json_grammar(rhs="abc"), r"rules\[0\].productions\[0\].rhs: expected a list of symbols"),
        (_json_grammar(prob=True), r"\.prob: expected a number, got True"),
        (_json_grammar(prob="1"), r"\.prob: expected a number, got '1'"),
        (_json_grammar(prob=None), r"\.prob: expected a number, got None"),
        (_json_grammar(rhs=("a b",)), r"\.rhs\[0\]: bad symbol 'a b'"),
        (_json_grammar(rhs=("a->b",)), r"\.rhs\[0\]: bad symbol 'a->b'"),
        (_json_grammar(rhs=("a#b",)), r"bad symbol 'a#b'"),
        (_json_grammar(rhs=("[x]",)), r"bad symbol '\[x\]'"),
        (_json_grammar(rhs=("",)), r"bad symbol ''"),
        (_json_grammar(rhs=("a\x07",)), r"bad symbol 'a\\x07'"),
        (_json_grammar(rhs=("\ud800",)), r"bad symbol"),
        (_json_grammar(rhs=("<end>",)), r"reserved for the end of a sentence"),
        (_json_grammar(rhs=(1,)), r"\.rhs\[0\]: 1 is not a string"),
        (_json_grammar(lhs="S->"), r"rules\[0\].lhs: bad symbol 'S->'"),
        (_json_grammar(extra_key=1), r"top level: unknown key 'extra_key'"),
        ({"rules": []}, r"top level: missing key 'start'"),
        ([1, 2], r"top level: expected an object"),
        ({"start": "S", "rules": {"lhs": "S"}}, r"rules: expected a list of rules"),
        (
            {"start": "S", "rules": [{"lhs": "S", "productions": [{"rhs": ["a"], "prob": 1}] * 2}]},
            r"production a is listed twice",
        ),
        (_json_grammar(prob=2), r"probability 2.0 is outside \[0, 1\]"),
    ],
)
def test_json_fields_of_the_wrong_type_are_errors(data, message):
    with pytest.raises(GrammarError, match=message):
        grammar_from_json(data, "g.json")


def test_json_reader_takes_integers_and_round_trips(tmp_path):
    assert grammar_from_json(_json_grammar(prob=1)) == Grammar.uniform({"S": [["a"]]})
    grammar = read_grammar(TOOLBOX_DATA / "toolbox_fig8.pcfg")
    for suffix in (".json", ".pcfg"):
        path = tmp_path / f"g{suffix}"
        write_grammar(grammar, path)
        assert read_grammar(path) == grammar


def test_the_text_reader_names_bad_symbols():
    for text, message in [
        ("S -> a\x07 [1.0]", r"<grammar>:1: rule S: bad symbol 'a\\x07'"),
        ("S -> <end> [1.0]", "reserved for the end of a sentence"),
        ("S-> -> a", "bad"),
    ]:
        with pytest.raises(GrammarError, match=message):
            parse_grammar(text)


def test_grammar_size_limit(monkeypatch):
    monkeypatch.setenv("MPGRAMMAR_MAX_GRAMMAR_SYMBOLS", "5")
    parse_grammar("S -> a b c | d e")
    with pytest.raises(LimitError, match=r"grammar of at least 6 right-hand-side symbols"):
        parse_grammar("S -> a b c | d e f")
    with pytest.raises(LimitError, match="MPGRAMMAR_MAX_GRAMMAR_SYMBOLS"):
        grammar_from_json(_json_grammar(rhs=tuple("abcdef")))


def test_demos_reader_checks_names_and_lengths(monkeypatch):
    with pytest.raises(GrammarError, match=r"d:2: bad symbol 'a\|b'"):
        parse_numbered_demos("a b\na|b c\n", "d")
    monkeypatch.setenv("MPGRAMMAR_MAX_DEMO_LENGTH", "3")
    assert parse_numbered_demos("a b c  # a comment of many words\n", "d") == [(1, ("a", "b", "c"))]
    with pytest.raises(LimitError, match=r"^d:2: demonstration of 4 primitives exceeds the limit"):
        parse_numbered_demos("a b\na b c d\n", "d")
    monkeypatch.setenv("MPGRAMMAR_MAX_DEMOS_PRIMITIVES", "4")
    with pytest.raises(LimitError, match=r"^d:3: demonstrations of at least 5 primitives"):
        parse_numbered_demos("a b\n\na b c\n", "d")


def test_induction_size_is_checked_before_any_work(monkeypatch):
    long_demo = tuple(f"t{i % 7}" for i in range(600))
    with pytest.raises(LimitError, match=r"line 2, has 600 primitives"):
        check_induction_size([(1, ("a", "b")), (2, long_demo)], "d")
    with pytest.raises(LimitError, match="MPGRAMMAR_MAX_INDUCTION_SYMBOLS"):
        induce([long_demo], InductionSettings(iterations=1))
    monkeypatch.setenv("MPGRAMMAR_MAX_INDUCTION_DEMOS", "2")
    check_induction_size([(1, ("a",)), (2, ("b",)), (3, ("a",))], "d")  # duplicates count once
    with pytest.raises(LimitError, match="induction of 3 distinct demonstrations"):
        check_induction_size([(1, ("a",)), (2, ("b",)), (3, ("c",))], "d")


def test_written_demos_read_back(tmp_path):
    demos = [("pick_near", "close"), ("home",)]
    write_demos(tmp_path / "d.demos", demos, "two")
    assert read_demos(tmp_path / "d.demos") == demos


# -- round trips: whatever a reader accepts, the text format writes and reads back -----------

_symbols = st.text(
    st.characters(codec="utf-8", blacklist_categories=("Cs",)), min_size=1, max_size=6
)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.lists(_symbols, min_size=1, max_size=3), min_size=1, max_size=4))
def test_every_accepted_json_grammar_round_trips_through_the_text_format(rhss):
    data = {
        "start": "S",
        "rules": [
            {"lhs": "S", "productions": [{"rhs": rhs, "prob": 1 / len(rhss)} for rhs in rhss]}
        ],
    }
    try:
        grammar = grammar_from_json(json.loads(json.dumps(data)))
    except GrammarError:
        return
    assert all(symbol_problem(s) is None for p in grammar.productions for s in p.rhs)
    assert parse_grammar(str(grammar)) == grammar
    assert grammar_from_json(json.loads(json.dumps(grammar_to_json(grammar)))) == grammar


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_every_accepted_demos_text_round_trips(text):
    try:
        demos = [demo for _, demo in parse_numbered_demos(text, "d")]
    except GrammarError:
        return
    from grammar.demos import format_demos

    assert [demo for _, demo in parse_numbered_demos(format_demos(demos), "d")] == demos
