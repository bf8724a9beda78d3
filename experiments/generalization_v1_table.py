"""The README's every-agent table of the tic-tac-toe v1 generalisation runs.

    python -m experiments.generalization_v1_table [RESULTS]

``RESULTS`` (default ``results/v1gen``) holds the ``mpgrammar generalization`` runs the README
names: ``lang10-poisson`` (pcfg, replay, ngram, beam), ``lang10-mdl`` (pcfg), languages only;
``physics-poisson`` (pcfg, replay), ``physics-mdl`` (pcfg), ``physics-others`` (ngram, beam) and
``physics-bc`` (bc) in physics. Each cell: recall / precision (means over the language run's
seeds; bc's from its rollouts) / model-guided success (``experiments.v1_situations``, mean over
the same seeds) / successes in physics with the 95% Wilson interval.
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

from agents.evaluation import wilson_interval
from agents.generalization_report import read_runs
from agents.registry import load_agent
from experiments.v1_situations import model_guided_success

#: (label, language run or None for bc, agent, physics run)
SERIES = (
    ("pcfg (grammar-poisson)", "lang10-poisson", "pcfg", "physics-poisson"),
    ("pcfg (mdl)", "lang10-mdl", "pcfg", "physics-mdl"),
    ("replay", "lang10-poisson", "replay", "physics-poisson"),
    ("ngram", "lang10-poisson", "ngram", "physics-others"),
    ("beam", "lang10-poisson", "beam", "physics-others"),
    ("bc", None, "bc", "physics-bc"),
)
COUNTS = (1, 2, 4, 8, 16)


def table(root: Path) -> str:
    """The Markdown table (module docstring)."""
    cells: dict[tuple[str, int], str] = {}
    for label, language, agent, physics in SERIES:
        language_rows = [r for r in read_runs(root / (language or physics)) if r["agent"] == agent]
        physics_rows = [r for r in read_runs(root / physics) if r["agent"] == agent]
        for k in COUNTS:
            rows = [r for r in language_rows if r["demos"] == k]
            if not rows:
                cells[label, k] = "not run"
                continue
            recall = statistics.fmean(r["recall"] for r in rows)
            precision = statistics.fmean(r["precision"] for r in rows)
            guided = "-"
            if language is not None:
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
        "| agent | " + " | ".join(f"k = {k}" for k in COUNTS) + " |",
        "|---|" + "---:|" * len(COUNTS),
    ]
    for label, *_ in SERIES:
        lines.append(f"| {label} | " + " | ".join(cells[label, k] for k in COUNTS) + " |")
    replay = [r for r in read_runs(root / "lang10-poisson") if r["agent"] == "replay"]
    shares = [
        statistics.fmean(
            int(r["distinct_demonstrations"]) / int(r["valid_sentences"])
            for r in replay
            if r["demos"] == k
        )
        for k in COUNTS
    ]
    lines.append("| distinct demos / valid | " + " | ".join(f"{s:.2f}" for s in shares) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    print(table(Path(args[0] if args else "results/v1gen")), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
