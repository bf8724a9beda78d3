"""Re-estimation of rule probabilities by inside-outside EM (Baker 1979) on Earley forests.

Works for grammars in any form: the expected rule counts come from the packed forest of
:mod:`grammar.forest`, which depends only on the grammar's structure. Each distinct sequence is
parsed once and weighted by its multiplicity; the forests are reused across rounds (only the
probabilities change), and callers may pass forests they already have.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from grammar.demos import check_terminals
from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.forest import ParseForest
from grammar.model import Grammar, Production

_NEG_INF = -math.inf


@dataclass(frozen=True, slots=True)
class InsideOutsideResult:
    """The outcome of :func:`inside_outside`.

    Args:
        grammar: the re-estimated grammar (same productions in the same order).
        log_likelihood: sum over demonstrations (with multiplicity) of the inside
            log-probability under ``grammar``.
        rounds: EM rounds performed (re-estimations).
        history: (rounds + 1,) log-likelihoods, the first under the input grammar, the last
            equal to ``log_likelihood``. Non-decreasing up to rounding (EM).
    """

    grammar: Grammar
    log_likelihood: float
    rounds: int
    history: tuple[float, ...]


def count_distinct(demos: Iterable[Sequence[str]]) -> dict[tuple[str, ...], int]:
    """Distinct sequences with their multiplicities, in order of first occurrence."""
    counts: dict[tuple[str, ...], int] = {}
    for demo in demos:
        key = tuple(demo)
        counts[key] = counts.get(key, 0) + 1
    return counts


def parse_all(
    grammar: Grammar,
    sequences: Iterable[tuple[str, ...]],
    forests: Mapping[tuple[str, ...], ParseForest] | None = None,
    parser: EarleyParser | None = None,
) -> dict[tuple[str, ...], ParseForest]:
    """The forest of each sequence, taken from ``forests`` when present, else parsed.

    Raises:
        GrammarError: a sequence holds a symbol that is not a terminal of the grammar.
    """
    out: dict[tuple[str, ...], ParseForest] = {}
    for sequence in sequences:
        forest = forests.get(sequence) if forests is not None else None
        if forest is None:
            if parser is None:
                parser = EarleyParser(grammar)
            forest = parser.parse(sequence)
        out[sequence] = forest
    return out


def parse_numbered_demos(
    grammar: Grammar,
    numbered: Iterable[tuple[int, tuple[str, ...]]],
    demos_source: str,
    grammar_source: str = "the grammar",
) -> dict[tuple[str, ...], ParseForest]:
    """The forest of each distinct demonstration of a DEMOS file, every one in the language.

    Args:
        grammar: the PCFG.
        numbered: ``(line, demonstration)`` pairs, from :func:`grammar.demos.read_numbered_demos`.
        demos_source: the DEMOS file's name, for messages.
        grammar_source: the grammar's name, for messages.

    Raises:
        GrammarError: ``demos:line: unknown primitive 'x'`` or ``demos:line: not in the language
            of grammar`` for the first offending demonstration.
    """
    numbered = list(numbered)
    check_terminals(numbered, grammar.terminals, demos_source)
    parser = EarleyParser(grammar)
    forests: dict[tuple[str, ...], ParseForest] = {}
    for number, demo in numbered:
        if demo not in forests:
            forest = parser.parse(demo)
            if forest.parse_count == 0:
                raise GrammarError(
                    f"{demos_source}:{number}: not in the language of {grammar_source}"
                )
            forests[demo] = forest
    return forests


def log_likelihood(
    grammar: Grammar,
    demos: Iterable[Sequence[str]],
    average: bool = False,
    forests: Mapping[tuple[str, ...], ParseForest] | None = None,
    parser: EarleyParser | None = None,
) -> float:
    """The log-likelihood of the demonstrations under the grammar.

    Args:
        grammar: the PCFG (its probabilities are used, also with reused ``forests``).
        demos: the demonstrations; duplicates count.
        average: False: sum of inside log-probabilities (log Σ_τ Π ρ). True: the paper's
            Section IV-A.1 likelihood, the average over parse trees, log((1/|parse|) Σ_τ Π ρ),
            where ``|parse|`` counts the trees of probability > 0
            (:meth:`grammar.forest.ParseForest.log_average_with`).
        forests: forests already parsed under this grammar's structure, keyed by sequence.
        parser: a parser of ``grammar`` to use for sequences without a forest.

    Returns:
        The sum over demonstrations; -inf when some demonstration has no parse.
    """
    distinct = count_distinct(demos)
    parsed = parse_all(grammar, distinct, forests, parser)
    log_probs = np.array([p.log_prob for p in grammar.productions])
    total = 0.0
    for sequence, multiplicity in distinct.items():
        forest = parsed[sequence]
        if forest.parse_count == 0:
            return _NEG_INF
        value = forest.log_average_with(log_probs) if average else forest.log_inside_with(log_probs)
        total += multiplicity * value
    return total


def inside_outside(
    grammar: Grammar,
    demos: Iterable[Sequence[str]],
    max_rounds: int = 100,
    tolerance: float = 1e-6,
    forests: Mapping[tuple[str, ...], ParseForest] | None = None,
) -> InsideOutsideResult:
    """Re-estimate the grammar's probabilities by EM on the demonstrations.

    Each round computes the expected number of uses of every production (posterior over the
    parse trees of each demonstration, times its multiplicity) and sets each production's
    probability to its share of its nonterminal's expected count. Rounds stop when the
    log-likelihood gain of a round is below ``tolerance`` or after ``max_rounds``. The result is
    deterministic.

    Zero expected counts: a production whose expected count is 0 (no parse of any
    demonstration uses it) gets probability 0 and stays in the grammar, so the structure (and
    any forest) stays valid. A nonterminal whose productions all have expected count 0 (used by
    no parse) keeps its input probabilities. Every demonstration keeps probability > 0: each
    production of one of its trees has a positive expected count.

    Args:
        grammar: the PCFG whose structure is kept.
        demos: the demonstrations (sequences of terminals); duplicates count.
        max_rounds: at most this many re-estimations (0: only evaluate).
        tolerance: stop once a round gains less log-likelihood than this.
        forests: forests of (some of) the distinct demonstrations under this grammar's
            structure, keyed by the demonstration as a tuple; the rest are parsed.

    Returns:
        The re-estimated grammar, its log-likelihood (sum of inside log-probabilities), the
        number of rounds and the history of log-likelihoods.

    Raises:
        GrammarError: a demonstration has a symbol that is not a terminal, or has probability 0
            (no parse, or only parses through probability-0 productions) under ``grammar``;
            ``max_rounds < 0`` or a NaN ``tolerance`` (``-inf`` runs all ``max_rounds``).
    """
    if max_rounds < 0:
        raise GrammarError(f"max_rounds must be >= 0, got {max_rounds}")
    if math.isnan(tolerance):
        raise GrammarError("tolerance must be a number, got nan")
    problem = EMProblem(grammar, demos, forests)
    probs = problem.initial_probs
    likelihood, counts = problem.e_step(probs)
    if likelihood == _NEG_INF:
        problem.raise_for_impossible(probs)
    history = [float(likelihood)]
    rounds = 0
    while rounds < max_rounds:
        new_probs = problem.m_step(counts, probs)
        new_likelihood, new_counts = problem.e_step(new_probs)
        rounds += 1
        history.append(float(new_likelihood))
        probs, counts = new_probs, new_counts
        if new_likelihood - likelihood < tolerance:
            break
        likelihood = new_likelihood
    return InsideOutsideResult(problem.grammar_with(probs), history[-1], rounds, tuple(history))


class EMProblem:
    """The fixed part of inside-outside: distinct sequences, multiplicities, forests.

    :func:`inside_outside` is a loop over :meth:`e_step` and :meth:`m_step`; they are public
    for callers (and the benchmark) that drive rounds themselves.

    Args:
        grammar: the PCFG whose structure is kept.
        demos: the demonstrations; duplicates count.
        forests: already parsed forests keyed by sequence (the rest are parsed).

    Raises:
        GrammarError: no demonstrations, or a symbol that is not a terminal.
    """

    def __init__(
        self,
        grammar: Grammar,
        demos: Iterable[Sequence[str]],
        forests: Mapping[tuple[str, ...], ParseForest] | None = None,
    ) -> None:
        distinct = count_distinct(demos)
        if not distinct:
            raise GrammarError("inside_outside needs at least one demonstration")
        parsed = parse_all(grammar, distinct, forests)
        self.grammar = grammar
        self.sequences = list(distinct)
        self.weights = [float(distinct[s]) for s in self.sequences]
        self.forests = [parsed[s] for s in self.sequences]
        position = {lhs: i for i, lhs in enumerate(grammar.nonterminals)}
        self.lhs_index = np.array([position[p.lhs] for p in grammar.productions])
        self.initial_probs = np.array([p.prob for p in grammar.productions], dtype=np.float64)

    def e_step(self, probs: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        """Log-likelihood and expected production counts (weighted by multiplicity).

        Args:
            probs: (n_productions,) probabilities aligned with ``grammar.productions``.

        Returns:
            ``(log_likelihood, counts)``; ``(-inf, zeros)`` if some sequence has probability 0.
        """
        with np.errstate(divide="ignore"):
            log_probs = np.log(probs)
        total = 0.0
        counts = np.zeros(len(probs))
        for weight, forest in zip(self.weights, self.forests, strict=True):
            log_inside, expected = forest.expected_counts(log_probs)
            if log_inside == _NEG_INF:
                return _NEG_INF, np.zeros(len(probs))
            total += weight * log_inside
            counts += weight * expected
        return total, counts

    def m_step(
        self, counts: NDArray[np.float64], probs: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """New probabilities: each count over its nonterminal's total (unused: unchanged)."""
        lhs_index = self.lhs_index
        totals = np.bincount(lhs_index, weights=counts)[lhs_index]
        used = totals > 0.0
        new = probs.copy()
        new[used] = counts[used] / totals[used]
        return new

    def grammar_with(self, probs: NDArray[np.float64]) -> Grammar:
        """The grammar with these probabilities (same productions, same order)."""
        productions = self.grammar.productions
        return Grammar(
            tuple(
                Production(p.lhs, p.rhs, float(prob))
                for p, prob in zip(productions, probs, strict=True)
            ),
            self.grammar.start,
        )

    def raise_for_impossible(self, probs: NDArray[np.float64]) -> None:
        """Raise for the first sequence of probability 0.

        Raises:
            GrammarError: naming the sequence and why.
        """
        with np.errstate(divide="ignore"):
            log_probs = np.log(probs)
        for sequence, forest in zip(self.sequences, self.forests, strict=True):
            if forest.log_inside_with(log_probs) == _NEG_INF:
                shown = " ".join(sequence[:12]) + (" ..." if len(sequence) > 12 else "")
                why = "no parse" if forest.parse_count == 0 else "only probability-0 parses"
                raise GrammarError(
                    f"demonstration '{shown}' has probability 0 under the grammar ({why})"
                )
