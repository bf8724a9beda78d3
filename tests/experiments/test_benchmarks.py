"""Smoke tests of ``mpgrammar bench parser | induction`` on tiny settings (no timings checked)."""

from __future__ import annotations

from experiments.benchmarks import induction, parser
from grammar.demos import read_demos
from grammar.text import read_grammar


def test_parser_benchmark_rows() -> None:
    toolbox = read_grammar(parser.DATA / "toolbox_fig8.pcfg")
    demos = read_demos(parser.DATA / "toolbox.demos")
    row = parser.compare("toolbox 1", toolbox, demos[0], repeats=1, nltk_repeats=1)
    assert row.note == "1 trees; Viterbi agrees" and row.ours_ms > 0 and row.baseline_ms > 0
    dense = parser.compare("dense 5", parser.dense_grammar(), tuple("abab"), 1, 1)
    # 5 bracketings of 4 leaves; S or A at the 2 inner nodes below the root and the 4 leaves.
    assert dense.note == "320 trees; Viterbi agrees"
    em = parser.em_row("EM round, toolbox", toolbox, demos, repeats=1)
    assert em.ours_ms > 0 and "inside_outside(max_rounds=1)" in em.note
    table = parser.format_table([row, dense, em])
    lines = table.splitlines()
    assert [line.split(" | ")[0] for line in lines if line.endswith("agrees |")] == [
        "| toolbox 1",
        "| dense 5",
    ]
    assert sum(line.startswith("| EM round") for line in lines) == 1


def test_induction_benchmark_tables() -> None:
    table = induction.length_table(iterations=2)
    assert [line.split(" | ")[1] for line in table.splitlines()[2:]] == ["10", "20", "40", "80"]
    table = induction.demos_count_table(iterations=2)
    rows = [line.split(" | ") for line in table.splitlines()[2:]]
    assert [row[1] for row in rows] == ["10", "100", "1000"] * 2
    assert all(int(row[2]) <= 4 for row in rows)  # the paper's grammars: 4 and 3 sentences
