"""Grammar model validation, the text format, JSON, and sampling."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from grammar.errors import GrammarError
from grammar.model import Grammar, Production
from grammar.sampling import sample, sample_many
from grammar.text import (
    format_grammar,
    grammar_from_json,
    grammar_to_json,
    parse_grammar,
    pretty,
    read_grammar,
    write_grammar,
)

TICTACTOE_DATA = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data"
TOOLBOX_DATA = Path(__file__).resolve().parents[2] / "envs" / "toolbox" / "data"
ENVS = Path(__file__).resolve().parents[2] / "envs"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("S -> a [1.5]", r"<g>:1: rule S: probability 1.5 is outside \[0, 1\]"),
        ("S -> a [-0.1] | b", r"<g>:1: rule S: probability -0.1 is outside \[0, 1\]"),
        ("S -> a [0.5] | b [0.4]", r"<g>:1: rule S: probabilities sum to 0.9, not 1"),
        ("S -> a [0.7]\nA -> b [0.5] | c [0.4]", r"<g>:1: rule S: probabilities sum"),
        ("S -> a\nA -> [1.0]", r"<g>:2: rule A: empty production"),
        ("S -> a\nA -> b", r"<g>:2: rule A: unreachable from the start symbol S"),
        ("S -> a | A\nA -> A b", r"<g>:2: rule A: derives no terminal string"),
        ("S -> A | a\nA -> A | b", r"unit-production cycle A -> A"),
        ("S -> A | c\nA -> B | a\nB -> A | b", r"unit-production cycle A -> B -> A"),
        ("S -> a [x]", r"<g>:1: rule S: probability 'x' is not a number"),
        ("| a", r"<g>:1: '\|' continues no rule"),
        ("S a b", r"<g>:1: expected 'LHS -> production'"),
        ("S -> a | a", r"production a is listed twice"),
        ("S -> a [0.8] | b [0.7] | c", r"explicit probabilities already exceed 1"),
        ("# only a comment\n", r"<g>: no rules"),
    ],
)
def test_invalid_grammars_name_line_and_rule(text, message):
    with pytest.raises(GrammarError, match=message):
        parse_grammar(text, "<g>")


def test_unit_cycle_message_names_the_cycle_line():
    with pytest.raises(GrammarError, match=r"<g>:2: unit-production cycle A -> B -> A"):
        parse_grammar("S -> A | c\nA -> B | a\nB -> A | b", "<g>")


def test_production_checks_probability_and_emptiness():
    with pytest.raises(GrammarError, match="empty production"):
        Production("S", ())
    with pytest.raises(GrammarError, match="outside"):
        Production("S", ("a",), float("nan"))
    assert Production("S", ["a", "b"], 0.5).rhs == ("a", "b")
    assert str(Production("MOVE", ("pick_near", "TO"), 0.4)) == "MOVE -> pick_near TO [0.4]"


def test_uniform_share_for_missing_probabilities():
    grammar = parse_grammar("S -> a | b | c\n  | d [0.4]")
    probs = {p.rhs: p.prob for p in grammar.productions_of("S")}
    assert probs == pytest.approx({("a",): 0.2, ("b",): 0.2, ("c",): 0.2, ("d",): 0.4}, abs=1e-15)
    grammar = parse_grammar("S -> a | b | c")
    assert [p.prob for p in grammar.productions] == [1 / 3] * 3


@pytest.mark.parametrize("name", ["tictactoe_fig4b.pcfg", "toolbox_fig8.pcfg"])
def test_text_round_trip_is_exact(name):
    grammar = read_grammar(ENVS / name.split("_")[0] / "data" / name)
    text = format_grammar(grammar)
    again = parse_grammar(text)
    assert again == grammar and hash(again) == hash(grammar)
    assert format_grammar(again) == text
    assert [p.prob for p in again.productions] == [p.prob for p in grammar.productions]


def test_round_trip_of_awkward_probabilities(tmp_path):
    grammar = Grammar.uniform({"S": [["a"], ["b"], ["c"], ["S", "S"], ["A"]], "A": [["a", "a"]]})
    assert parse_grammar(format_grammar(grammar)) == grammar
    path = tmp_path / "g.pcfg"
    write_grammar(grammar, path)
    assert read_grammar(path) == grammar


def test_json_round_trip(tmp_path):
    grammar = read_grammar(TOOLBOX_DATA / "toolbox_fig8.pcfg")
    data = json.loads(json.dumps(grammar_to_json(grammar)))
    assert grammar_from_json(data) == grammar
    path = tmp_path / "g.json"
    write_grammar(grammar, path)
    assert read_grammar(path) == grammar
    with pytest.raises(GrammarError, match="top level: missing key 'start'"):
        grammar_from_json({"rules": []})
    path.write_text("{ nope", encoding="utf-8")
    with pytest.raises(GrammarError, match=r"g.json:1: invalid JSON"):
        read_grammar(path)


def test_equality_ignores_listing_order():
    one = parse_grammar("S -> A B [1.0]\nA -> a [0.3] | b [0.7]\nB -> c [1.0]")
    two = parse_grammar("S -> A B [1.0]\nB -> c [1.0]\nA -> b [0.7] | a [0.3]")
    assert one == two and hash(one) == hash(two)
    assert one != parse_grammar("S -> A B [1.0]\nA -> a [0.4] | b [0.6]\nB -> c [1.0]")
    assert one.structure == two.structure
    assert one.terminals == ("a", "b", "c") and one.nonterminals == ("S", "A", "B")


def test_pretty_prints_the_paper_layout():
    grammar = read_grammar(TICTACTOE_DATA / "tictactoe_fig4b.pcfg")
    lines = pretty(grammar).splitlines()
    assert lines[0] == "START \u2192 MOVE (1.00)"
    assert lines[1] == "MOVE  \u2192 pick_near TO (0.40)"
    assert lines[2] == "        pick_far TO (0.60)"


def test_missing_grammar_file_is_a_grammar_error(tmp_path):
    with pytest.raises(GrammarError, match=r"missing.pcfg: cannot read grammar"):
        read_grammar(tmp_path / "missing.pcfg")


def test_sampling_is_reproducible_and_in_the_language():
    grammar = read_grammar(TICTACTOE_DATA / "tictactoe_fig4b.pcfg")
    first = sample_many(grammar, 50, np.random.default_rng(7))
    again = sample_many(grammar, 50, np.random.default_rng(7))
    other = sample_many(grammar, 50, np.random.default_rng(8))
    assert first == again and first != other
    assert all(len(s) == 5 and s[0] in ("pick_near", "pick_far") for s in first)
    # Frequencies follow the probabilities: P(pick_near) = 0.4; 2000 draws, seed 1, 4 sigma.
    draws = sample_many(grammar, 2000, np.random.default_rng(1))
    share = sum(s[0] == "pick_near" for s in draws) / 2000
    assert abs(share - 0.4) < 4 * (0.4 * 0.6 / 2000) ** 0.5


def test_sampling_length_guard_raises():
    grammar = parse_grammar("S -> S S [0.9] | a [0.1]")  # supercritical: runs away
    with pytest.raises(GrammarError, match="sampling exceeded 100 symbols"):
        for seed in range(20):
            sample(grammar, np.random.default_rng(seed), max_length=100)
