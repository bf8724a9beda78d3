"""The README's every-agent table of the tic-tac-toe v1 generalisation runs.

    python -m experiments.studies.generalization.v1_table [RESULTS]

``RESULTS`` (default ``results/v1gen``) holds the ``mpgrammar generalization`` runs the README
names; which run folders each row reads is the study's settings (``settings.toml``,
``[v1_table]``): ``lang10-poisson`` (pcfg, replay, ngram, beam), ``lang10-mdl`` (pcfg),
languages only; ``physics-poisson`` (pcfg, replay), ``physics-mdl`` (pcfg), ``physics-others``
(ngram, beam) and ``physics-bc`` (bc) in physics. Each cell: recall / precision (means over the
language run's seeds; bc's from its rollouts) / model-guided success
(:mod:`experiments.studies.generalization.v1_situations`, mean over the same seeds) / successes
in physics with the 95% Wilson interval.
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

from agents.evaluation import wilson_interval
from agents.registry import load_agent
from experiments.studies.errors import StudyError
from experiments.studies.generalization.report import read_runs
from experiments.studies.generalization.settings import TableSettings, generalization_settings
from experiments.studies.generalization.v1_situations import model_guided_success


def table(root: Path, settings: TableSettings | None = None) -> str:
    """The Markdown table (module docstring) of the runs under ``root``, as ``settings`` lay it
    out (default: the study's ``[v1_table]``)."""
    chosen = generalization_settings().v1_table if settings is None else settings
    counts = chosen.counts
    cells: dict[tuple[str, int], str] = {}
    for series in chosen.series:
        label, language, agent = series.label, series.language, series.agent
        physics = series.physics
        language_rows = [r for r in read_runs(root / (language or physics)) if r["agent"] == agent]
        physics_rows = [r for r in read_runs(root / physics) if r["agent"] == agent]
        for k in counts:
            rows = [r for r in language_rows if r["demos"] == k]
            if not rows:
                cells[label, k] = "not run"
                continue
            recall = statistics.fmean(r["recall"] for r in rows)
            precision = statistics.fmean(r["precision"] for r in rows)
            guided = "-"
            if language:
                runs = root / language / "runs"
                values = []
                for r in rows:
                    name = f"{r['task']}-{agent}-k{k}-seed{r['seed']}"
                    values.append(
                        model_guided_success(load_agent(agent, runs / name / "agent").model)
                    )
                guided = f"{statistics.fmean(values):.3f}"
            measured = [r for r in physics_rows if r["demos"] == k]
            successes = sum(int(r["successes"]) for r in measured)
            episodes = sum(int(r["episodes"]) for r in measured)
            low, high = wilson_interval(successes, episodes)
            physics_cell = (
                f"{successes}/{episodes} [{low:.2f}, {high:.2f}]" if episodes else "not run"
            )
            cells[label, k] = f"{recall:.2f} / {precision:.2f} / {guided} / {physics_cell}"
    lines = [
        "| agent | " + " | ".join(f"k = {k}" for k in counts) + " |",
        "|---|" + "---:|" * len(counts),
    ]
    for series in chosen.series:
        row = " | ".join(cells[series.label, k] for k in counts)
        lines.append(f"| {series.label} | {row} |")
    replay = [r for r in read_runs(root / chosen.demonstrated_share) if r["agent"] == "replay"]
    shares = [
        statistics.fmean(
            int(r["distinct_demonstrations"]) / int(r["valid_sentences"])
            for r in replay
            if r["demos"] == k
        )
        for k in counts
    ]
    lines.append("| distinct demos / valid | " + " | ".join(f"{s:.2f}" for s in shares) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    try:
        print(table(Path(args[0] if args else "results/v1gen")), end="")
    except StudyError as error:
        print(f"generalization.v1_table: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
