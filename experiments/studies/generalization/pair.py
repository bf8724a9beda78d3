"""Two agents of ``mpgrammar generalization`` runs side by side, and several runs in one plot.

    python -m experiments.studies.generalization.pair \\
        --first results/lang/pcfg:pcfg --second results/lang:replay \\
        --physics-first results/physics:pcfg --physics-second results/physics:replay

prints, per number of demonstrations, the ratio of the first agent's mean recall to the
second's (with its range over seeds), the first's precision and the difference of their success
rates with Newcombe's paired 95% interval over the episodes both ran on the same reset seeds
(:func:`paired_comparison`).
``--plot OUT.png --series LABEL=DIR:AGENT[+DIR:AGENT] ...`` draws the runs' summaries in one
figure (each series relabelled, e.g. ``pcfg (mdl)``; its success from the run after ``+`` if
given).
A run is a ``generalization --out`` directory; its rows are read back from ``runs/*.json``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.evaluation import paired_difference_interval
from experiments.studies.errors import StudyError
from experiments.studies.generalization.report import (
    plot_generalization,
    read_runs,
    summarise,
)


def run_rows(spec: str) -> list[dict[str, Any]]:
    """The rows of ``DIR:AGENT`` (a run directory and one of its agents).

    Raises:
        StudyError: not ``DIR:AGENT``, or no such agent's rows in the run.
    """
    directory, _, agent = spec.rpartition(":")
    if not directory or not agent:
        raise StudyError(f"expected DIR:AGENT, got {spec!r}")
    rows = [r for r in read_runs(Path(directory)) if r["agent"] == agent]
    if not rows:
        raise StudyError(f"no {agent!r} rows in {directory}/runs")
    return rows


def paired_comparison(
    first: Sequence[Mapping[str, Any]],
    second: Sequence[Mapping[str, Any]],
    physics_first: Sequence[Mapping[str, Any]] | None = None,
    physics_second: Sequence[Mapping[str, Any]] | None = None,
) -> list[dict[str, Any]]:
    """Two agents side by side per count: the ratio of their mean recalls (and its range over
    the seeds both have), the first's precision, and the difference of their success rates with
    Newcombe's paired interval (:func:`agents.evaluation.paired_difference_interval`) over the
    episodes both ran on the same reset seeds (pooled over seeds).

    Args:
        first, second: the two agents' rows (one per count and seed) for the languages.
        physics_first, physics_second: the rows with episodes (default: ``first`` and
            ``second``), e.g. a run of fewer seeds in physics.

    Raises:
        StudyError: a pair of physics rows did not run on the same reset seeds.
    """

    def by_cell(rows: Sequence[Mapping[str, Any]]) -> dict[tuple[int, int], Mapping[str, Any]]:
        return {(int(r["demos"]), int(r["seed"])): r for r in rows}

    language_a, language_b = by_cell(first), by_cell(second)
    physics_a = by_cell(first if physics_first is None else physics_first)
    physics_b = by_cell(second if physics_second is None else physics_second)
    table = []
    for k in sorted({demos for demos, _ in language_a.keys() & language_b.keys()}):
        seeds = sorted(s for d, s in language_a.keys() & language_b.keys() if d == k)
        recall_a = [float(language_a[k, s]["recall"]) for s in seeds]
        recall_b = [float(language_b[k, s]["recall"]) for s in seeds]
        ratios = [a / b for a, b in zip(recall_a, recall_b, strict=True) if b > 0]
        row: dict[str, Any] = {
            "demos": k,
            "seeds": len(seeds),
            "recall_first": statistics.fmean(recall_a),
            "recall_second": statistics.fmean(recall_b),
            "recall_ratio": statistics.fmean(recall_a) / statistics.fmean(recall_b)
            if any(recall_b)
            else math.nan,
            "recall_ratio_min": min(ratios) if ratios else math.nan,
            "recall_ratio_max": max(ratios) if ratios else math.nan,
            "precision_first": statistics.fmean(
                float(language_a[k, s]["precision"]) for s in seeds
            ),
            "precision_first_min": min(float(language_a[k, s]["precision"]) for s in seeds),
        }
        outcomes_a: list[bool] = []
        outcomes_b: list[bool] = []
        physics_seeds = []
        for d, s in sorted(physics_a.keys() & physics_b.keys()):
            a, b = physics_a[d, s], physics_b[d, s]
            if d != k or not int(a["episodes"]) or not int(b["episodes"]):
                continue
            if a.get("eval_seed") != b.get("eval_seed") or a["episodes"] != b["episodes"]:
                raise StudyError(f"k={k} seed {s}: the two runs did not meet the same situations")
            outcomes_a += [c == "1" for c in a["episode_successes"]]
            outcomes_b += [c == "1" for c in b["episode_successes"]]
            physics_seeds.append(s)
        row["physics_seeds"] = len(physics_seeds)
        row["episodes"] = len(outcomes_a)
        if outcomes_a:
            difference, low, high = paired_difference_interval(outcomes_a, outcomes_b)
            row |= {
                "successes_first": sum(outcomes_a),
                "successes_second": sum(outcomes_b),
                "success_difference": difference,
                "difference_low": low,
                "difference_high": high,
            }
        table.append(row)
    return table


def markdown_comparison(
    table: Sequence[Mapping[str, Any]], first: str, second: str, ratio_target: float = 1.5
) -> str:
    """:func:`paired_comparison`'s rows as a Markdown table."""
    lines = [
        f"| k | {first} recall | {second} recall | ratio [per-seed range] (>= {ratio_target}?) | "
        f"{first} precision (min) | {first} success | {second} success | "
        "difference [95% CI, Newcombe paired] |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in table:
        met = "yes" if row["recall_ratio"] >= ratio_target else "no"
        if row["episodes"]:
            n = row["episodes"]
            physics = (
                f"{row['successes_first']}/{n} | {row['successes_second']}/{n} | "
                f"{row['success_difference']:+.3f} [{row['difference_low']:+.3f}, "
                f"{row['difference_high']:+.3f}] |"
            )
        else:
            physics = "not measured | not measured | |"
        lines.append(
            f"| {row['demos']} | {row['recall_first']:.3f} | {row['recall_second']:.3f} | "
            f"{row['recall_ratio']:.2f} [{row['recall_ratio_min']:.2f}, "
            f"{row['recall_ratio_max']:.2f}] ({met}) | {row['precision_first']:.3f} "
            f"({row['precision_first_min']:.3f}) | {physics}"
        )
    return "\n".join(lines) + "\n"


def series_summary(label: str, language: str, physics: str = "") -> list[dict[str, Any]]:
    """One plotted series: the summary (:func:`summarise`) of the rows of ``language``
    (``DIR:AGENT``) under the agent name ``label``, their success taken from the run
    ``physics`` (``DIR:AGENT``, e.g. one of fewer seeds in physics) if given: not measured
    (0 episodes, NaN rates) at a count that run lacks.

    Raises:
        StudyError: a ``DIR:AGENT`` that names no rows.
    """
    rows = summarise([{**row, "agent": label} for row in run_rows(language)])
    if not physics:
        return rows
    measured = {
        row["demos"]: row for row in summarise([{**r, "agent": label} for r in run_rows(physics)])
    }
    for row in rows:
        other = measured.get(row["demos"])
        for key in ("episodes", "successes", "success", "success_low", "success_high"):
            unmeasured = 0 if key in ("episodes", "successes") else math.nan
            row[key] = other[key] if other else unmeasured
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.studies.generalization.pair")
    parser.add_argument("--first", metavar="DIR:AGENT", help="the languages of the first agent")
    parser.add_argument("--second", metavar="DIR:AGENT", help="the languages of the second")
    parser.add_argument("--physics-first", metavar="DIR:AGENT", help="default: --first")
    parser.add_argument("--physics-second", metavar="DIR:AGENT", help="default: --second")
    parser.add_argument("--ratio-target", type=float, default=1.5)
    parser.add_argument("--plot", metavar="PNG", help="draw --series in one figure")
    parser.add_argument(
        "--series",
        nargs="+",
        default=[],
        metavar="LABEL=DIR:AGENT[+DIR:AGENT]",
        help="one line per series; after '+', the run its success comes from",
    )
    parser.add_argument("--title", default="tictactoe-v1")
    args = parser.parse_args(argv)
    try:
        if args.first and args.second:
            first, second = run_rows(args.first), run_rows(args.second)
            table = paired_comparison(
                first,
                second,
                run_rows(args.physics_first) if args.physics_first else None,
                run_rows(args.physics_second) if args.physics_second else None,
            )
            names = (args.first.rpartition(":")[2], args.second.rpartition(":")[2])
            print(markdown_comparison(table, *names, ratio_target=args.ratio_target), end="")
        if args.plot:
            summary = []
            for item in args.series:
                label, _, spec = item.partition("=")
                language, _, physics = spec.partition("+")
                summary += series_summary(label, language, physics)
            plot_generalization(summary, Path(args.plot), args.title)
            print(f"written: {args.plot}")
    except StudyError as error:
        print(f"generalization.pair: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
