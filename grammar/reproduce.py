"""The paper's two experiments (Section V) as data: settings, a run, and the series for the plots.

The demonstrations and the paper's best grammars are files (``tictactoe.demos``,
``tictactoe_fig4b.pcfg``, ``toolbox.demos``, ``toolbox_fig8.pcfg``) in a data directory that the
caller passes (the CLI passes ``experiments/data``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from grammar.demos import read_demos
from grammar.errors import GrammarError
from grammar.files import read_text_file
from grammar.induction import (
    InductionResult,
    InductionSettings,
    chain_paths,
    induce,
    make_posterior,
)
from grammar.mcmc import TemperatureSchedule
from grammar.model import Grammar
from grammar.naming import name_nonterminals
from grammar.posterior import Score
from grammar.priors import PRIORS
from grammar.structure import Structure
from grammar.text import read_grammar, write_grammar

REPRODUCE_CHAINS = {"tictactoe": 16, "toolbox": 2}
"""Independent chains of 400 iterations each per reproduction (the best is reported). One
chain of this exact sampler reaches a grammar at least as good as the paper's in about 1 of 5
tic-tac-toe runs (it usually ends in a local optimum 0.055 nats below, two rules of two turns
each) and in every toolbox run we tried (10 of 10); 16 chains make a tic-tac-toe failure rare
(about 0.8^16 = 3 %)."""

MIN_OCCURRENCES = 2
"""Chunk only sequences, and insert only nonterminals, that occur at least twice (the paper's
domains: 1). Chunking a sequence that occurs once compresses nothing; with the paper's domains
most of the 400 proposals go to such chunks and the chain rarely reaches the paper's grammars."""


@dataclass(frozen=True, slots=True)
class Experiment:
    """One of the paper's experiments.

    Attributes:
        name: ``tictactoe`` or ``toolbox``.
        demos_file: the demonstrations' file name in the data directory.
        reference_file: the paper's best grammar's file name.
        settings: the paper's hyper-parameters (and this package's schedule).
        paper_accepted: the paper's number of accepted grammars out of 400.
    """

    name: str
    demos_file: str
    reference_file: str
    settings: InductionSettings
    paper_accepted: int


SCHEDULE = TemperatureSchedule(initial=0.3, final=0.03)
"""The temperature schedule of both reproductions (the package default)."""

EXPERIMENTS = {
    "tictactoe": Experiment(
        "tictactoe",
        "tictactoe.demos",
        "tictactoe_fig4b.pcfg",
        InductionSettings(
            eta_rules=5,
            eta_productions=2,
            eta_length=3,
            operator_weights={"merge": 1, "split": 1, "chunk": 1, "insert": 1},
            iterations=400,
            schedule=SCHEDULE,
            chains=REPRODUCE_CHAINS["tictactoe"],
            min_occurrences=MIN_OCCURRENCES,
        ),
        324,
    ),
    "toolbox": Experiment(
        "toolbox",
        "toolbox.demos",
        "toolbox_fig8.pcfg",
        InductionSettings(
            eta_rules=9,
            eta_productions=2,
            eta_length=2,
            operator_weights={"merge": 1, "split": 1, "chunk": 2, "insert": 2},
            iterations=400,
            schedule=SCHEDULE,
            chains=REPRODUCE_CHAINS["toolbox"],
            min_occurrences=MIN_OCCURRENCES,
        ),
        303,
    ),
}


@dataclass(frozen=True, slots=True)
class Reproduction:
    """A reproduced experiment.

    Attributes:
        experiment: what was run.
        result: the induction's result.
        grammar: the best grammar with readable names.
        reference: the paper's grammar re-estimated on the same demonstrations, and its score.
        trace_path: the trace of the chain that found the best grammar.
        demos: the demonstrations.
    """

    experiment: Experiment
    result: InductionResult
    grammar: Grammar
    reference: Score
    trace_path: Path | None
    demos: list[tuple[str, ...]] = field(default_factory=list)


def reproduce(
    name: str,
    data_dir: str | Path,
    seed: int = 0,
    out_dir: str | Path | None = None,
    iterations: int | None = None,
    chains: int | None = None,
    progress: bool = False,
) -> Reproduction:
    """Run experiment ``name`` with the paper's settings.

    Args:
        name: ``tictactoe`` or ``toolbox``.
        data_dir: the directory with the demonstrations and the paper's grammars.
        seed: the root seed.
        out_dir: where to write ``NAME.trace.jsonl`` (per chain) and ``NAME.best.pcfg``.
        iterations: override the paper's 400 (for quick checks).
        chains: override :data:`REPRODUCE_CHAINS`.
        progress: show progress bars.

    Raises:
        GrammarError: an unknown experiment or missing data.
    """
    if name not in EXPERIMENTS:
        raise GrammarError(f"unknown experiment {name!r} (one of {', '.join(EXPERIMENTS)})")
    experiment = EXPERIMENTS[name]
    data_dir = Path(data_dir)
    demos = read_demos(data_dir / experiment.demos_file)
    settings = replace(
        experiment.settings,
        seed=seed,
        iterations=experiment.settings.iterations if iterations is None else iterations,
        chains=experiment.settings.chains if chains is None else chains,
    )
    trace_path = best_path = None
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        trace_path = out / f"{name}.trace.jsonl"
        best_path = out / f"{name}.best.pcfg"
    result = induce(demos, settings, trace_path=trace_path, best_path=best_path, progress=progress)
    named = name_nonterminals(result.grammar)
    if best_path is not None:
        write_grammar(named, best_path)
    reference = make_posterior(demos, settings).score(
        Structure.from_grammar(read_grammar(data_dir / experiment.reference_file))
    )
    best_chain = 0
    if result.chains:
        best_chain = max(
            range(len(result.chains)), key=lambda k: result.chains[k].best_log_posterior
        )
    return Reproduction(
        experiment,
        result,
        named,
        reference,
        chain_paths(trace_path, best_chain, settings.chains),
        [tuple(d) for d in demos],
    )


def accepted_series(trace_path: str | Path) -> dict[str, list[float]]:
    """From a trace: for every accepted grammar (the initial one first), the posterior under
    each prior normalised over the accepted grammars (``posterior:NAME``, summing to 1) and the
    normalised likelihood (``likelihood``); ``index`` numbers the accepted grammars.

    Raises:
        GrammarError: the trace cannot be read.
    """
    lines = read_text_file(trace_path, "trace").splitlines()
    rows = []
    for number, line in enumerate(lines, start=1):
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            raise GrammarError(f"{trace_path}:{number}: not a JSON line") from None
        if record.get("accepted") and record.get("log_likelihood") is not None:
            rows.append(record)
    series: dict[str, list[float]] = {"index": [float(i) for i in range(len(rows))]}
    for prior in PRIORS:
        values = [
            (r["log_prior"][prior] if r["log_prior"][prior] is not None else -math.inf)
            + r["log_likelihood"]
            for r in rows
        ]
        series[f"posterior:{prior}"] = _normalise(values)
    series["likelihood"] = _normalise([r["log_likelihood"] for r in rows])
    return series


def _normalise(log_values: list[float]) -> list[float]:
    if not log_values:
        return []
    top = max(log_values)
    weights = [math.exp(v - top) for v in log_values]
    total = math.fsum(weights)
    return [w / total for w in weights]
