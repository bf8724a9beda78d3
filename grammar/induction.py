"""Grammar induction from demonstrations: the entry point behind ``mpgrammar induce``.

:func:`induce` builds the initial grammar (Fig. 4a), the posterior and the proposal, and runs
either ``chains`` independent Metropolis-Hastings chains (in parallel processes, seeds spawned
from one :class:`numpy.random.SeedSequence`) or the beam-search baseline.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from grammar.demos import check_induction_size
from grammar.errors import GrammarError
from grammar.initial import initial_grammar
from grammar.mcmc import ChainResult, MetropolisHastings, TemperatureSchedule, write_best
from grammar.model import Grammar
from grammar.operators import CanFollow
from grammar.posterior import Posterior
from grammar.priors import make_prior
from grammar.proposal import ProposalDistribution
from grammar.structure import Structure


@dataclass(frozen=True, slots=True)
class InductionSettings:
    """Everything that defines a run besides the demonstrations.

    Args:
        prior: a name of :data:`grammar.priors.PRIORS`.
        eta_rules: eta_calR, the desired number of rules.
        eta_productions: eta_R, the desired number of productions per rule.
        eta_length: eta_r, the desired production length.
        operator_weights: eta_op for merge, split, chunk, insert.
        iterations: proposals per chain.
        seed: the root seed.
        chains: independent chains.
        search: ``"mcmc"`` or ``"beam"``.
        schedule: the temperature schedule of eq. (15).
        average: the paper's average over parse trees in the likelihood (False: plain inside).
        can_follow: the merge continuity relation (a set of pairs or a picklable callable).
        beam_width: states kept per step of the beam search.
        min_occurrences: restrict chunk and insert to what occurs this often (1: the paper's
            domains; 2, the default, see :data:`grammar.reproduce.MIN_OCCURRENCES`).
        duplicate_probability: the probability that a split keeps two variants of a production.

    Raises:
        GrammarError: an unknown search, fewer than 0 iterations, 1 chain, 1 beam state or
            1 occurrence, or bad operator weights (see :class:`ProposalDistribution`).
    """

    prior: str = "grammar-poisson"
    eta_rules: float = 5.0
    eta_productions: float = 2.0
    eta_length: float = 3.0
    operator_weights: Mapping[str, float] = field(
        default_factory=lambda: {"merge": 1.0, "split": 1.0, "chunk": 1.0, "insert": 1.0}
    )
    iterations: int = 400
    seed: int = 0
    chains: int = 1
    search: str = "mcmc"
    schedule: TemperatureSchedule = field(default_factory=TemperatureSchedule)
    average: bool = True
    can_follow: CanFollow | None = None
    beam_width: int = 3
    min_occurrences: int = 2
    duplicate_probability: float = 0.25

    def __post_init__(self) -> None:
        if self.search not in ("mcmc", "beam"):
            raise GrammarError(f"unknown search {self.search!r} (mcmc or beam)")
        for label, value, least in (
            ("iterations", self.iterations, 0),
            ("chains", self.chains, 1),
            ("beam_width", self.beam_width, 1),
            ("min_occurrences", self.min_occurrences, 1),
        ):
            if value < least:
                raise GrammarError(f"{label} must be >= {least}, got {value}")
        # Checks the operator weights and the duplicate probability (before any worker starts).
        ProposalDistribution(self.operator_weights, None, self.duplicate_probability)


@dataclass(frozen=True, slots=True)
class InductionResult:
    """The best grammar and how it was found.

    Attributes:
        grammar: the best grammar (probabilities re-estimated; internal nonterminal names).
        log_posterior: its log posterior.
        accepted: accepted proposals of the chain that found it (beam: expanded states).
        iterations: iterations per chain (beam: the steps run, at most ``settings.iterations``).
        chains: the result of every chain (empty for beam search).
        seconds: timings of the chain that found the best grammar.
    """

    grammar: Grammar
    log_posterior: float
    accepted: int
    iterations: int
    chains: tuple[ChainResult, ...] = ()
    seconds: dict[str, float] = field(default_factory=dict)


def make_posterior(demos: Sequence[Sequence[str]], settings: InductionSettings) -> Posterior:
    prior = make_prior(
        settings.prior, settings.eta_rules, settings.eta_productions, settings.eta_length
    )
    return Posterior(demos, prior, average=settings.average)


def chain_paths(path: str | Path | None, chain: int, chains: int) -> Path | None:
    """``path`` itself for one chain, else ``name.chainK.suffix``."""
    if path is None:
        return None
    path = Path(path)
    if chains == 1:
        return path
    return path.with_name(f"{path.stem}.chain{chain}{path.suffix}")


_PARENT_PID: int | None = None  # in a worker process: the pid of the run's process


def _init_worker(parent_pid: int) -> None:
    global _PARENT_PID
    _PARENT_PID = parent_pid
    # Ctrl-C reaches the whole process group: the parent terminates the workers, which would
    # otherwise each print a KeyboardInterrupt traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _check_parent() -> None:
    """In a worker: exit at once when the parent is gone (so no chain runs on orphaned).

    The trace is flushed line by line and the best grammar replaced atomically, so leaving at
    once loses nothing; nobody would collect the result.
    """
    if _PARENT_PID is not None and os.getppid() != _PARENT_PID:
        os._exit(1)


def run_chain(
    demos: Sequence[Sequence[str]],
    settings: InductionSettings,
    seed: np.random.SeedSequence,
    chain: int,
    trace_path: str | Path | None,
    best_path: str | Path | None,
    progress: bool,
) -> ChainResult:
    """One chain (also the body of a worker process)."""
    posterior = make_posterior(demos, settings)
    proposal = ProposalDistribution(
        settings.operator_weights,
        settings.can_follow,
        settings.duplicate_probability,
        settings.min_occurrences,
    )
    sampler = MetropolisHastings(posterior, proposal, settings.schedule)
    initial = Structure.from_grammar(initial_grammar(demos))
    bar: Any = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=settings.iterations, position=chain, desc=f"chain {chain}", leave=True)

    def callback(iteration: int, best: float) -> None:
        _check_parent()
        if bar is not None:
            bar.update(1)
            if iteration % 10 == 0 or iteration == settings.iterations:
                bar.set_postfix(best=f"{best:.3f}")

    try:
        return sampler.run(
            initial,
            settings.iterations,
            np.random.default_rng(seed),
            trace_path=trace_path,
            best_path=best_path,
            chain=chain,
            on_iteration=callback,
        )
    finally:
        if bar is not None:
            bar.close()


def induce(
    demos: Sequence[Sequence[str]],
    settings: InductionSettings | None = None,
    trace_path: str | Path | None = None,
    best_path: str | Path | None = None,
    progress: bool = False,
) -> InductionResult:
    """Find the grammar with the highest posterior.

    Args:
        demos: the demonstrations.
        settings: the run's settings (defaults: the paper's tic-tac-toe settings).
        trace_path: the JSONL trace (``name.chainK.jsonl`` per chain when chains > 1).
        best_path: the best grammar so far (per chain likewise; the overall best is written to
            ``best_path`` itself at the end).
        progress: show a progress bar with the best log posterior.

    Raises:
        GrammarError: bad settings or demonstrations.
        LimitError: the demonstrations are too long for the induction's memory bound
            (:func:`grammar.demos.check_induction_size`; checked before any work).
        KeyboardInterrupt: the run was interrupted; with several chains the workers are
            terminated (and stop by themselves when the parent process is killed); their traces
            and best grammars so far stay on disk.
    """
    settings = settings or InductionSettings()
    demos = [tuple(d) for d in demos]
    check_induction_size(list(enumerate(demos, start=1)))
    if settings.search == "beam":
        from grammar.beam import beam_search

        return beam_search(demos, settings, trace_path=trace_path, best_path=best_path)
    seeds = np.random.SeedSequence(settings.seed).spawn(settings.chains)
    arguments = [
        (
            demos,
            settings,
            seeds[k],
            k,
            chain_paths(trace_path, k, settings.chains),
            chain_paths(best_path, k, settings.chains),
            progress,
        )
        for k in range(settings.chains)
    ]
    if settings.chains == 1:
        results = [run_chain(*arguments[0])]
    else:
        # An interrupt of the parent alone (kill -INT) terminates the workers; a killed parent
        # leaves none running on either: every worker polls its parent's pid each iteration.
        # (concurrent.futures could hang in shutdown after a KeyboardInterrupt.)
        processes = min(settings.chains, os.cpu_count() or 1)
        pool = multiprocessing.Pool(processes, _init_worker, (os.getpid(),))
        try:
            results = pool.starmap_async(run_chain, arguments).get()
            pool.close()
        except BaseException:
            pool.terminate()
            raise
        finally:
            pool.join()
    best = max(results, key=lambda r: r.best_log_posterior)
    if best_path is not None and settings.chains > 1:
        write_best(best_path, best.best)
    return InductionResult(
        best.best,
        best.best_log_posterior,
        best.accepted,
        settings.iterations,
        tuple(results),
        best.seconds,
    )
