"""The generalisation grid's files: the per-run table, the summary over seeds and the plot.

Summary per (agent, count): precision and recall are means over seeds (with their range);
success is pooled over seeds (successes / episodes) with its 95% Wilson interval, which is what
a reader compares between agents at one count.
"""

from __future__ import annotations

import csv
import math
import statistics
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.evaluation import wilson_interval
from experiments.studies.errors import StudyError
from grammar.files import write_text_file
from mpgrammar.files import atomic_write

CSV_FIELDS = (
    "agent",
    "demos",
    "seed",
    "precision",
    "recall",
    "success",
    "episodes",
    "successes",
    "success_low",
    "success_high",
    "support_size",
    "support_precision",
    "language_method",
    "distinct_demonstrations",
    "valid_sentences",
    "build_s",
    "prior",
    "eval_seed",
    "episode_successes",
)


def read_runs(out_dir: Path) -> list[dict[str, Any]]:
    """The rows the jobs of a run wrote (``out_dir/runs/*.json``), e.g. to rebuild the report
    of an interrupted run.

    Raises:
        StudyError: a row file is not JSON.
    """
    from mpgrammar.files import parse_json

    rows = []
    for path in sorted((out_dir / "runs").glob("*.json")):
        rows.append(parse_json(path.read_text(), str(path), StudyError))
    return rows


def summarise(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per (agent, count), in the rows' agent order then by count."""
    groups: dict[tuple[str, int], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["agent"], int(row["demos"])), []).append(row)
    agents = list(dict.fromkeys(row["agent"] for row in rows))
    summary = []
    for (agent, demos), group in sorted(
        groups.items(), key=lambda item: (agents.index(item[0][0]), item[0][1])
    ):
        episodes = sum(int(r["episodes"]) for r in group)
        successes = sum(int(r["successes"]) for r in group)
        low, high = wilson_interval(successes, episodes)
        summary.append(
            {
                "agent": agent,
                "demos": demos,
                "seeds": len(group),
                "precision": statistics.fmean(float(r["precision"]) for r in group),
                "precision_min": min(float(r["precision"]) for r in group),
                "recall": statistics.fmean(float(r["recall"]) for r in group),
                "recall_min": min(float(r["recall"]) for r in group),
                "recall_max": max(float(r["recall"]) for r in group),
                "episodes": episodes,
                "successes": successes,
                "success": successes / episodes if episodes else math.nan,
                "success_low": low if episodes else math.nan,
                "success_high": high if episodes else math.nan,
                "language_method": group[0]["language_method"].split(" (")[0],
                # the recall of memorising the draws: what an agent above it generalised
                "demonstrated_share": statistics.fmean(
                    int(r["distinct_demonstrations"]) / int(r["valid_sentences"]) for r in group
                ),
            }
        )
    return summary


def markdown_summary(
    task: str,
    summary: Sequence[Mapping[str, Any]],
    valid_sentences: int,
    omitted: Mapping[str, str],
    failures: Sequence[Mapping[str, Any]] = (),
) -> str:
    """The summary as a Markdown table, with the agents left out and the failed jobs below."""
    lines = [
        f"Generalisation on {task} ({valid_sentences} valid sentences): means over seeds "
        "(recall's range over seeds in brackets); success pooled over seeds, 95% Wilson CI.",
        "",
        "| agent | demos | seeds | precision | recall [min, max] | success [95% CI] | language |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for row in summary:
        if row["episodes"]:
            success = (
                f"{row['success']:.2f} [{row['success_low']:.2f}, {row['success_high']:.2f}] "
                f"({row['successes']}/{row['episodes']})"
            )
        else:
            success = "not measured"
        lines.append(
            f"| {row['agent']} | {row['demos']} | {row['seeds']} | {row['precision']:.3f} | "
            f"{row['recall']:.3f} [{row['recall_min']:.2f}, {row['recall_max']:.2f}] | "
            f"{success} | {row['language_method']} |"
        )
    for agent, reason in omitted.items():
        lines.append(f"\n{agent} omitted: {reason}.")
    for failure in failures:
        lines.append(f"\nFAILED: {failure.get('error', failure)}")
    return "\n".join(lines) + "\n"


def write_generalization_report(
    rows: Sequence[Mapping[str, Any]],
    out_dir: Path,
    task: str,
    omitted: Mapping[str, str],
    failures: Sequence[Mapping[str, Any]] = (),
) -> str:
    """Write ``generalization.csv``, ``generalization.md`` and ``generalization.png``.

    Returns:
        the Markdown summary.
    """
    with atomic_write(out_dir / "generalization.csv", StudyError, "table") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(CSV_FIELDS), extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    summary = summarise(rows)
    markdown = markdown_summary(task, summary, int(rows[0]["valid_sentences"]), omitted, failures)
    write_text_file(out_dir / "generalization.md", markdown, "summary")
    plot_generalization(summary, out_dir / "generalization.png", task)
    return markdown


def _colour(agent: str) -> str:
    """One colour per kind; a variant label (``"pcfg (mdl)"``) takes its kind's."""
    from agents.registry import AGENT_KINDS

    kinds = list(AGENT_KINDS)
    kind = agent.split(" (")[0]
    return f"C{kinds.index(kind) % 10}" if kind in kinds else "grey"


def plot_generalization(summary: Sequence[Mapping[str, Any]], path: Path, task: str) -> None:
    """Recall, precision and success against the number of demonstrations, one line per agent
    (means over seeds; success pooled, with its Wilson interval as error bars)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("recall", "recall of the valid language"), ("precision", "precision"))
    measured = any(row["episodes"] for row in summary)
    columns = len(panels) + int(measured)
    figure, axes = plt.subplots(1, columns, figsize=(4.6 * columns, 3.8), squeeze=False)
    agents = list(dict.fromkeys(row["agent"] for row in summary))
    for index, agent in enumerate(agents):
        group = [row for row in summary if row["agent"] == agent]
        xs = [row["demos"] for row in group]
        # a small horizontal offset per agent keeps overlapping lines (recall 1.0) visible
        shift = [x * 2 ** (0.03 * (index - (len(agents) - 1) / 2)) for x in xs]
        style = {
            "marker": "o",
            "label": agent,
            "linewidth": 2.2 if agent.split(" (")[0] == "pcfg" else 1.4,
            "color": _colour(agent),  # one colour per kind, whichever kinds a run has
            "linestyle": "--" if " (" in agent else "-",  # a variant of its kind
        }
        for axis, (key, _) in zip(axes[0], panels, strict=False):
            axis.plot(shift, [row[key] for row in group], **style)
        if measured:
            rates = [row["success"] for row in group]
            # clipped at 0: Wilson's bound at a rate of 0 or 1 can differ from it by rounding
            errors = [
                [max(0.0, r - row["success_low"]) for r, row in zip(rates, group, strict=True)],
                [max(0.0, row["success_high"] - r) for r, row in zip(rates, group, strict=True)],
            ]
            axes[0][-1].errorbar(shift, rates, yerr=errors, capsize=3, **style)
    first = [row for row in summary if row["agent"] == agents[0]]
    axes[0][0].plot(
        [row["demos"] for row in first],
        [row["demonstrated_share"] for row in first],
        color="black",
        linestyle=":",
        label="distinct demonstrations / valid",
    )
    counts = sorted({row["demos"] for row in summary})
    titles = [title for _, title in panels] + (["success in physics (95% CI)"] if measured else [])
    for axis, title in zip(axes[0], titles, strict=True):
        axis.set_xscale("log", base=2)
        axis.set_xticks(counts, [str(c) for c in counts])
        axis.set_xlabel("demonstrations")
        axis.set_title(f"{task}: {title}", fontsize=10)
        axis.set_ylim(-0.03, 1.05)
        axis.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8, loc="lower right")
    figure.tight_layout()
    try:
        with atomic_write(path, StudyError, "plot", binary=True) as handle:
            figure.savefig(handle, dpi=110, format="png")
    finally:
        plt.close(figure)
