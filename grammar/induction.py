"""Grammar induction from demonstrations: the entry point behind ``mpgrammar induce``.

:func:`induce` builds the initial grammar (Fig. 4a), the posterior and the proposal, and runs
either ``chains`` independent Metropolis-Hastings chains (in parallel processes, seeds spawned
from one :class:`numpy.random.SeedSequence`) or the beam-search baseline.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from grammar.beam import beam_search
from grammar.demos import check_induction_size
from grammar.initial import initial_grammar
from grammar.mcmc import ChainResult, MetropolisHastings, write_best
from grammar.settings import InductionResult, InductionSettings, make_posterior
from grammar.structure import Structure

__all__ = ["InductionResult", "InductionSettings", "chain_paths", "induce", "make_posterior"]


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
    proposal = settings.proposal()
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
        best.irreversible,
    )
