"""Parser benchmark: our Earley engine beside NLTK's ViterbiParser, and EM on reused forests.

In one run, on the same grammars and sequences:

* ours = parse + exact parse count + inside probability (sum over all trees) + Viterbi tree,
  against ``nltk.ViterbiParser`` (best tree only), for the paper's three toolbox
  demonstrations (40 primitives) under the Fig. 8 grammar, and for a dense ambiguous grammar
  (every binary production over two nonterminals plus two terminals, 12 productions, so
  ``a``/``b`` strings of length n have Catalan-many trees) at lengths 5, 10, 20, 40;
* one inside-outside round on forests that are reused, against parsing the sequences afresh.

Times are the best of ``repeats`` runs (wall clock, ``time.perf_counter``), which is the most
stable figure on a shared machine. The Viterbi log-probabilities of both parsers are checked
to agree. Run: ``python -m experiments.benchmarks.parser`` or ``mpgrammar bench parser``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grammar.demos import read_demos
from grammar.earley import EarleyParser
from grammar.inside_outside import EMProblem, inside_outside
from grammar.model import Grammar
from grammar.text import read_grammar

DATA = Path(__file__).resolve().parents[1] / "data"


@dataclass(frozen=True)
class Row:
    case: str
    ours_ms: float
    baseline_ms: float
    note: str = ""

    @property
    def ratio(self) -> float:
        return self.baseline_ms / self.ours_ms


def best_time_ms(function: Callable[[], object], repeats: int) -> float:
    """The best wall-clock time of ``repeats`` calls, in milliseconds."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best * 1e3


def dense_grammar() -> Grammar:
    """X -> Y Z for all X, Y, Z in {S, A}, and X -> a | b: uniform, highly ambiguous."""
    nonterminals = ["S", "A"]
    return Grammar.uniform(
        {
            x: [[y, z] for y in nonterminals for z in nonterminals] + [["a"], ["b"]]
            for x in nonterminals
        }
    )


def to_nltk(grammar: Grammar):  # type: ignore[no-untyped-def]
    from nltk.grammar import PCFG, Nonterminal, ProbabilisticProduction

    productions = [
        ProbabilisticProduction(
            Nonterminal(p.lhs),
            [Nonterminal(s) if grammar.is_nonterminal(s) else s for s in p.rhs],
            prob=p.prob,
        )
        for p in grammar.productions
    ]
    return PCFG(Nonterminal(grammar.start), productions)


def ours(parser: EarleyParser, sequence: tuple[str, ...]) -> float:
    forest = parser.parse(sequence)
    _ = forest.parse_count, forest.log_inside
    best = forest.viterbi()
    assert best is not None
    return best[0]


def compare(
    case: str, grammar: Grammar, sequence: tuple[str, ...], repeats: int, nltk_repeats: int
) -> Row:
    import nltk

    parser = EarleyParser(grammar)
    viterbi = nltk.ViterbiParser(to_nltk(grammar))
    try:
        baseline = nltk.ViterbiParser(to_nltk(grammar), max_time=None)
        viterbi = baseline
    except TypeError:  # older NLTK without a time limit
        pass
    ours_log_prob = ours(parser, sequence)
    nltk_log_prob = next(iter(viterbi.parse(list(sequence)))).logprob() * math.log(2)
    agree = abs(ours_log_prob - nltk_log_prob) <= 1e-9 * max(1.0, abs(ours_log_prob))
    forest = parser.parse(sequence)
    note = f"{forest.parse_count:.3g} trees; Viterbi {'agrees' if agree else 'DIFFERS'}"
    return Row(
        case,
        best_time_ms(lambda: ours(parser, sequence), repeats),
        best_time_ms(lambda: next(iter(viterbi.parse(list(sequence)))), nltk_repeats),
        note,
    )


def em_row(case: str, grammar: Grammar, demos: list[tuple[str, ...]], repeats: int) -> Row:
    """One EM round (E-step + M-step) on reused forests beside parsing the demos afresh."""
    parser = EarleyParser(grammar)
    forests = {demo: parser.parse(demo) for demo in demos}
    problem = EMProblem(grammar, demos, forests)
    probs = problem.initial_probs

    def one_round() -> object:
        _, counts = problem.e_step(probs)
        return problem.m_step(counts, probs)

    whole = best_time_ms(
        lambda: inside_outside(grammar, demos, max_rounds=1, tolerance=-math.inf, forests=forests),
        repeats,
    )
    return Row(
        case,
        best_time_ms(one_round, repeats),
        best_time_ms(lambda: [parser.parse(d) for d in demos], repeats),
        f"a whole inside_outside(max_rounds=1) call (2 E-steps, new Grammar): {whole:.3f} ms",
    )


def run(repeats: int = 7) -> list[Row]:
    toolbox = read_grammar(DATA / "toolbox_fig8.pcfg")
    demos = read_demos(DATA / "toolbox.demos")
    rows = [
        compare(f"toolbox demo {i + 1} (40, Fig. 8)", toolbox, demo, repeats, repeats)
        for i, demo in enumerate(demos)
    ]
    dense = dense_grammar()
    rng = np.random.default_rng(0)
    dense_sequences = {n: tuple(rng.choice(["a", "b"], n).tolist()) for n in (5, 10, 20, 40)}
    for n, sequence in dense_sequences.items():
        rows.append(compare(f"dense ambiguous, n = {n}", dense, sequence, repeats, 3))
    em_rows = [
        em_row("EM round, toolbox (3 demos)", toolbox, demos, repeats),
        em_row(
            "EM round, dense n = 20 (3 seqs)",
            dense,
            [tuple(rng.choice(["a", "b"], 20).tolist()) for _ in range(3)],
            repeats,
        ),
    ]
    return rows + em_rows


def format_table(rows: list[Row]) -> str:
    parse_rows = [r for r in rows if not r.case.startswith("EM")]
    em_rows = [r for r in rows if r.case.startswith("EM")]
    lines = [
        "| case | ours: parse + count + inside + Viterbi (ms) | NLTK ViterbiParser (ms) "
        "| NLTK / ours | notes |",
        "|---|---:|---:|---:|---|",
    ]
    lines += [
        f"| {r.case} | {r.ours_ms:.3f} | {r.baseline_ms:.3f} | {r.ratio:.1f}x | {r.note} |"
        for r in parse_rows
    ]
    lines += [
        "",
        "| case | one EM round (E + M step) on reused forests (ms) | fresh parse (ms) "
        "| parse / EM | notes |",
        "|---|---:|---:|---:|---|",
    ]
    lines += [
        f"| {r.case} | {r.ours_ms:.3f} | {r.baseline_ms:.3f} | {r.ratio:.1f}x | {r.note} |"
        for r in em_rows
    ]
    return "\n".join(lines)


def main() -> int:
    print(format_table(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
