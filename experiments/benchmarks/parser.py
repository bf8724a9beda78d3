"""Parser benchmark: our Earley engine beside NLTK's ViterbiParser, and EM on reused forests.

In one run, on the same grammars and sequences:

* ours = parse + exact parse count + inside probability (sum over all trees) + Viterbi tree,
  against ``nltk.ViterbiParser`` (best tree only), for the paper's three toolbox
  demonstrations (40 primitives) under the Fig. 8 grammar, and for a dense ambiguous grammar
  (every binary production over two nonterminals plus two terminals, 12 productions, so
  ``a``/``b`` strings of length n have Catalan-many trees) at lengths 5, 10, 20, 40;
* one inside-outside round on forests that are reused, against parsing the sequences afresh;
* ``next`` on large grammars (1,000 and 4,000 rules): a fresh parser and one next-terminal
  distribution, against the dense left-corner closure ``(I - P_L)^-1`` alone, the core of the
  previous prefix code (an N x N inverse; it also tabulated the closure and ran a quadratic FIRST
  fixpoint, so the previous cost was higher still). Peak memory of both by ``tracemalloc``, in
  separate runs from the timings.

Times are the best of ``repeats`` runs (wall clock, ``time.perf_counter``), which is the most
stable figure on a shared machine. The Viterbi log-probabilities of both parsers are checked
to agree. Run: ``python -m experiments.benchmarks.parser`` or ``mpgrammar bench parser``.
"""

from __future__ import annotations

import math
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from agents.induction import paper_experiment
from grammar.demos import read_demos
from grammar.earley import EarleyParser
from grammar.inside_outside import EMProblem, inside_outside
from grammar.left_corner import LeftCornerClosure
from grammar.model import Grammar, Production
from grammar.tables import ParserTables
from grammar.text import read_grammar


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


def left_corner_chain(n: int) -> Grammar:
    """N_i -> N_{i+1} t_i [0.5] | u_i [0.5] (50 terminals of each kind): a left-corner chain, so
    every N_i's left-corner closure holds all the N_j below it."""
    productions = []
    for i in range(n):
        below = (f"N{i + 1}",) if i + 1 < n else ()
        productions.append(Production(f"N{i}", (*below, f"t{i % 50}") if below else ("t0",), 0.5))
        productions.append(Production(f"N{i}", (f"u{i % 50}",), 0.5))
    return Grammar(tuple(productions))


def wide_grammar(n: int) -> Grammar:
    """START -> X_i for n nonterminals X_i -> t_j t_k: n + 1 rules, one wide choice."""
    productions = [Production("START", (f"X{i}",), 1.0 / n) for i in range(n)]
    productions += [Production(f"X{i}", (f"t{i % 50}", f"t{i * 7 % 50}"), 1.0) for i in range(n)]
    return Grammar(tuple(productions))


def dense_left_corner_closure(grammar: Grammar) -> np.ndarray:
    """(I - P_L)^-1 as the previous prefix code built it: dense, N x N."""
    tables = ParserTables.from_grammar(grammar)
    n_nt = tables.n_nonterminals
    left_corner = np.zeros((n_nt, n_nt))
    for p, lhs in enumerate(tables.production_lhs):
        head = tables.production_rhs[p][0]
        if head < n_nt:
            left_corner[lhs, head] += grammar.productions[p].prob
    return np.linalg.inv(np.eye(n_nt) - left_corner)


def peak_mb(function: Callable[[], object]) -> float:
    """Peak memory allocated (Python and numpy) while ``function`` runs, in MB."""
    tracemalloc.start()
    try:
        function()
        return tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()


def next_row(
    case: str, grammar: Grammar, prefix: tuple[str, ...], repeats: int, dense_repeats: int
) -> Row:
    """A fresh parser and ``next`` after ``prefix``, beside the dense closure alone."""

    def ours() -> dict[str, float]:
        return EarleyParser(grammar).next_distribution(prefix)

    # The start symbol's row of the closure, both ways.
    probs = [p.prob for p in grammar.productions]
    closure = LeftCornerClosure(ParserTables.from_grammar(grammar), probs).apply({0: 0.0})
    dense = dense_left_corner_closure(grammar)[0]
    agree = all(
        math.isclose(closure.get(y, -math.inf), math.log(v) if v > 0 else -math.inf, abs_tol=1e-9)
        for y, v in enumerate(dense)
        if v > 1e-300 or y in closure
    )
    note = (
        f"{len(grammar.nonterminals)} rules; memory {peak_mb(ours):.1f} MB vs "
        f"{peak_mb(lambda: dense_left_corner_closure(grammar)):.0f} MB; "
        f"closure {'agrees' if agree else 'DIFFERS'}"
    )
    return Row(
        case,
        best_time_ms(ours, repeats),
        best_time_ms(lambda: dense_left_corner_closure(grammar), dense_repeats),
        note,
    )


def run(repeats: int = 7) -> list[Row]:
    experiment = paper_experiment("toolbox")
    toolbox = read_grammar(experiment.reference_path)
    demos = read_demos(experiment.demos_path)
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
    next_rows = [
        next_row("next, left-corner chain, 1,000 rules", left_corner_chain(1000), ("u3",), 5, 3),
        next_row("next, left-corner chain, 4,000 rules", left_corner_chain(4000), ("u3",), 5, 1),
        next_row("next, START -> X_i, 4,001 rules", wide_grammar(4000), ("t3",), 5, 1),
    ]
    return rows + em_rows + next_rows


def format_table(rows: list[Row]) -> str:
    parse_rows = [r for r in rows if not r.case.startswith(("EM", "next"))]
    em_rows = [r for r in rows if r.case.startswith("EM")]
    next_rows = [r for r in rows if r.case.startswith("next")]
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
    lines += [
        "",
        "| case | ours: fresh parser + next (ms) | dense (I - P_L)^-1 alone, the previous "
        "method (ms) | dense / ours | notes |",
        "|---|---:|---:|---:|---|",
    ]
    lines += [
        f"| {r.case} | {r.ours_ms:.3f} | {r.baseline_ms:.3f} | {r.ratio:.1f}x | {r.note} |"
        for r in next_rows
    ]
    return "\n".join(lines)


def main() -> int:
    print(format_table(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
