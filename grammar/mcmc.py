"""Metropolis-Hastings over grammar structures (paper Section IV-C, eq. 15).

At iteration ``i`` a proposal ``G', op ~ q(G', op | G)`` (:mod:`grammar.proposal`) is accepted
with probability ``min(1, [p(G'|D) / p(G|D)]^(1/T_i) q(G, reverse(op) | G') / q(G', op | G))``;
an invalid proposal is a rejection. The best grammar seen (by log posterior) is returned.

The run writes as it goes: every iteration appends one JSON line to the trace (flushed), and the
best grammar so far is written with an atomic replace whenever it improves, so an interrupted run
leaves a valid trace and best grammar. Runs are reproducible bit for bit from the seed.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from grammar.errors import GrammarError
from grammar.files import open_trace, write_text_file
from grammar.model import Grammar
from grammar.posterior import Posterior, Score
from grammar.proposal import Proposal, ProposalDistribution
from grammar.structure import Structure
from grammar.text import format_grammar, grammar_file_text
from mpgrammar.files import LineLog


@dataclass(frozen=True, slots=True)
class TemperatureSchedule:
    """A geometric decay from ``initial`` to ``final`` over the run:
    ``T_i = initial * (final / initial) ** (i / (iterations - 1))``; ``final == initial`` gives
    a constant temperature (T = 1: the plain sampler of the posterior). The default 0.3 -> 0.03
    was chosen on the paper's two experiments (README, "Reproducing the paper"): it ends close
    to a hill-climber, which finding the best grammar of one short chain needs.

    Args:
        initial: the temperature of the first iteration.
        final: the temperature of the last iteration.

    Raises:
        GrammarError: a temperature that is not positive and finite.
    """

    initial: float = 0.3
    final: float = 0.03

    def __post_init__(self) -> None:
        for label, value in (("initial", self.initial), ("final", self.final)):
            if not 0.0 < value < math.inf:
                raise GrammarError(f"temperature {label} must be positive and finite, got {value}")

    def __call__(self, iteration: int, iterations: int) -> float:
        if iterations <= 1 or self.final == self.initial:
            return self.initial
        return self.initial * (self.final / self.initial) ** (iteration / (iterations - 1))


@dataclass(frozen=True, slots=True)
class ChainResult:
    """The outcome of one chain.

    Attributes:
        best: the grammar with the highest log posterior seen (probabilities re-estimated).
        best_structure: its structure.
        best_log_posterior: its log posterior.
        best_iteration: the iteration at which it was first seen (0: the initial grammar).
        accepted: the number of accepted proposals.
        irreversible: valid proposals without a reverse move (log q_reverse = -inf): always
            rejected; 0 when every move has a reverse (see :mod:`grammar.operators`).
        iterations: the number of iterations run.
        final: the structure of the chain's last state.
        visits: how many iterations ended in each state (keyed by canonical key) if recorded.
        seconds: wall time split into proposal, parse, reestimation, likelihood, prior, total.
    """

    best: Grammar
    best_structure: Structure
    best_log_posterior: float
    best_iteration: int
    accepted: int
    iterations: int
    final: Structure
    irreversible: int = 0
    visits: dict[Any, int] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)


def write_best(path: str | Path, grammar: Grammar) -> None:
    """Replace the best-grammar file atomically (JSON if it ends in ``.json``, else text)."""
    write_text_file(path, grammar_file_text(grammar, path), "best grammar")


class MetropolisHastings:
    """The sampler.

    Args:
        posterior: scores structures.
        proposal: the proposal distribution.
        schedule: the temperature schedule.
    """

    def __init__(
        self,
        posterior: Posterior,
        proposal: ProposalDistribution,
        schedule: TemperatureSchedule | None = None,
    ) -> None:
        self.posterior = posterior
        self.proposal = proposal
        self.schedule = schedule or TemperatureSchedule()

    def run(
        self,
        initial: Structure,
        iterations: int,
        rng: np.random.Generator,
        trace_path: str | Path | None = None,
        best_path: str | Path | None = None,
        chain: int = 0,
        record_visits: bool = False,
        on_iteration: Callable[[int, float], None] | None = None,
    ) -> ChainResult:
        """Run ``iterations`` proposals from ``initial``.

        Args:
            initial: the starting structure (must give every demonstration a parse).
            iterations: how many proposals.
            rng: the only source of randomness.
            trace_path: JSONL file, one line per iteration (line 0 is the initial grammar),
                truncated at the start.
            best_path: the best grammar so far in the text format, replaced atomically.
            chain: an index written into the trace.
            record_visits: count the state after every iteration (for tests of the stationary
                distribution).
            on_iteration: called with ``(iteration, best_log_posterior)`` after each iteration.
        """
        started = time.perf_counter()
        proposal_seconds = 0.0
        current = initial
        current_score = self.posterior.score(current)
        if current_score.grammar is None:
            raise ValueError("the initial grammar does not parse every demonstration")
        best, best_score, best_iteration = current, current_score, 0
        accepted = irreversible = 0
        visits: dict[Any, int] = {}
        trace: LineLog | None = None
        if trace_path is not None:
            trace = open_trace(trace_path)
        try:
            self._log(trace, 0, chain, None, True, current_score, 1.0, best_score)
            if best_path is not None:
                write_best(best_path, current_score.grammar)
            for iteration in range(1, iterations + 1):
                temperature = self.schedule(iteration - 1, iterations)
                clock = time.perf_counter()
                proposal = self.proposal.sample(current, rng)
                proposal_seconds += time.perf_counter() - clock
                score: Score | None = None
                accept = False
                if proposal.problem is None:
                    irreversible += proposal.log_reverse == -math.inf
                    score = self.posterior.score(proposal.structure)
                    if score.grammar is None:
                        # A split may lose a demonstration: likelihood 0, a rejection.
                        proposal = replace(proposal, problem="a demonstration has no parse")
                    log_ratio = (
                        (score.log_posterior - current_score.log_posterior) / temperature
                        + proposal.log_reverse
                        - proposal.log_forward
                    )
                    # Draw u for every valid proposal so the random stream is fixed by the seed.
                    u = rng.random()
                    accept = (
                        score.grammar is not None
                        and not math.isnan(log_ratio)
                        and (log_ratio >= 0 or math.log(u) < log_ratio)
                    )
                if accept and score is not None:
                    current, current_score = proposal.structure, score
                    accepted += 1
                    if score.log_posterior > best_score.log_posterior:
                        best, best_score, best_iteration = current, score, iteration
                        if best_path is not None and score.grammar is not None:
                            write_best(best_path, score.grammar)
                self._log(trace, iteration, chain, proposal, accept, score, temperature, best_score)
                if record_visits:
                    visits[current.key] = visits.get(current.key, 0) + 1
                if on_iteration is not None:
                    on_iteration(iteration, best_score.log_posterior)
        finally:
            if trace is not None:
                trace.close()
        seconds = dict(self.posterior.seconds)
        seconds["proposal"] = proposal_seconds
        seconds["total"] = time.perf_counter() - started
        assert best_score.grammar is not None
        return ChainResult(
            best_score.grammar,
            best,
            best_score.log_posterior,
            best_iteration,
            accepted,
            iterations,
            current,
            irreversible,
            visits,
            seconds,
        )

    @staticmethod
    def _log(
        trace: LineLog | None,
        iteration: int,
        chain: int,
        proposal: Proposal | None,
        accepted: bool,
        score: Score | None,
        temperature: float,
        best: Score,
    ) -> None:
        if trace is None:
            return
        record: dict[str, Any] = {
            "chain": chain,
            "iteration": iteration,
            "operator": proposal.operator if proposal else "initial",
            "move": proposal.description if proposal else "initial",
            "valid": proposal is None or proposal.problem is None,
            "problem": proposal.problem if proposal else None,
            "accepted": accepted,
            "temperature": temperature,
            "log_q_forward": _finite(proposal.log_forward) if proposal else None,
            "log_q_reverse": _finite(proposal.log_reverse) if proposal else None,
            "log_likelihood": _finite(score.log_likelihood) if score else None,
            "log_prior": {k: _finite(v) for k, v in score.log_priors.items()} if score else None,
            "log_posterior": _finite(score.log_posterior) if score else None,
            "best_log_posterior": _finite(best.log_posterior),
        }
        if accepted and score is not None and score.grammar is not None:
            record["grammar"] = format_grammar(score.grammar)
        trace.write_line(json.dumps(record))


def _finite(value: float) -> float | None:
    """JSON has no infinities: -inf (probability 0) is written as null."""
    return value if math.isfinite(value) else None
