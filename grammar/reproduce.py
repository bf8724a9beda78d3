"""The paper's experiments (Section V): a run of one, and the series for the plots.

An :class:`Experiment` is given: its demonstrations, the paper's best grammar, the settings and
the paper's accepted count. The paper's per-task values are the tasks' own
(``envs.registry.PaperSettings``); ``agents.induction.paper_experiment`` builds the experiment
from them with this module's :data:`SCHEDULE` and :data:`MIN_OCCURRENCES`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from grammar.demos import read_demos
from grammar.errors import GrammarError
from grammar.files import read_text_file, write_text_file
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
from grammar.text import format_grammar, read_grammar, write_grammar

MIN_OCCURRENCES = 2
"""The default domains chunk a sequence only if it occurs at least twice (or is a whole
production of a rule with several, see :mod:`grammar.operators.chunk`); the paper's chunk
any."""

SCHEDULE = TemperatureSchedule(initial=0.3, final=0.03)
"""The temperature schedule of both reproductions (the package default)."""


@dataclass(frozen=True, slots=True)
class Experiment:
    """One of the paper's experiments.

    Attributes:
        name: the task's name (``tictactoe``); names the output files.
        demos_path: the demonstrations (DEMOS file).
        reference_path: the paper's best grammar (grammar text format).
        settings: the paper's hyper-parameters (and this package's schedule).
        paper_accepted: the paper's number of accepted grammars out of its 400 iterations.
    """

    name: str
    demos_path: Path
    reference_path: Path
    settings: InductionSettings
    paper_accepted: int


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
        settings: the settings of the run.
        equals_paper_structure: the best grammar is the paper's up to renaming nonterminals.
    """

    experiment: Experiment
    result: InductionResult
    grammar: Grammar
    reference: Score
    trace_path: Path | None
    demos: list[tuple[str, ...]] = field(default_factory=list)
    settings: InductionSettings = field(default_factory=InductionSettings)
    equals_paper_structure: bool = False


def reproduce(
    experiment: Experiment,
    seed: int = 0,
    out_dir: str | Path | None = None,
    iterations: int | None = None,
    chains: int = 1,
    progress: bool = False,
    **overrides: Any,
) -> Reproduction:
    """Run ``experiment`` with its settings (the paper's: one chain of 400 iterations).

    Args:
        experiment: what to run (``agents.induction.paper_experiment`` builds the paper's).
        seed: the root seed.
        out_dir: where to write ``NAME.trace.jsonl`` (per chain), ``NAME.best.pcfg`` and
            ``NAME.summary.json`` (:func:`summary`).
        iterations: override the experiment's (the paper's 400), for quick checks.
        chains: independent chains (the paper ran one).
        progress: show progress bars.
        overrides: further :class:`InductionSettings` fields (``prior``, ``can_follow``,
            ``domains``, ``distinct``, ``schedule``, ...).

    Raises:
        GrammarError: missing or malformed data, or bad settings.
    """
    name = experiment.name
    demos = read_demos(experiment.demos_path)
    try:
        settings = replace(
            experiment.settings,
            seed=seed,
            iterations=experiment.settings.iterations if iterations is None else iterations,
            chains=chains,
            **overrides,
        )
    except TypeError as error:
        raise GrammarError(f"reproduce: {error}") from None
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
    paper = read_grammar(experiment.reference_path)
    reference = make_posterior(demos, settings).score(Structure.from_grammar(paper))
    best_chain = 0
    if result.chains:
        best_chain = max(
            range(len(result.chains)), key=lambda k: result.chains[k].best_log_posterior
        )
    run = Reproduction(
        experiment,
        result,
        named,
        reference,
        chain_paths(trace_path, best_chain, settings.chains),
        [tuple(d) for d in demos],
        settings,
        Structure.from_grammar(result.grammar) == Structure.from_grammar(paper),
    )
    if out_dir is not None:
        write_text_file(
            Path(out_dir) / f"{name}.summary.json",
            json.dumps(summary(run), indent=2) + "\n",
            "summary",
        )
    return run


def summary(run: Reproduction) -> dict[str, Any]:
    """The reproduction's figures (``NAME.summary.json``): the best and the paper's log
    posterior (the paper's grammar re-estimated and scored by the same posterior), whether the
    best grammar is the paper's up to renaming of nonterminals (probabilities ignored), the
    accepted and irreversible proposals of the chain that found it, the size of the continuity
    relation (0: none) and the temperature schedule."""
    settings = run.settings
    relation = settings.can_follow
    return {
        "experiment": run.experiment.name,
        "seed": settings.seed,
        "chains": settings.chains,
        "prior": settings.prior,
        "domains": settings.domains,
        "distinct": settings.distinct,
        "best_log_posterior": run.result.log_posterior,
        "paper_log_posterior": run.reference.log_posterior,
        "equals_paper_structure": run.equals_paper_structure,
        "accepted": run.result.accepted,
        "paper_accepted": run.experiment.paper_accepted,
        "iterations": run.result.iterations,
        "irreversible_proposals": run.result.irreversible,
        "continuity_pairs": 0 if relation is None or callable(relation) else len(relation),
        "temperature": {"initial": settings.schedule.initial, "final": settings.schedule.final},
        "grammar": format_grammar(run.grammar),
    }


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
