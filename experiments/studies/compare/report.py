"""The comparison's table (Markdown and CSV), steps-to-90% and the learning-curve plot.

Seeds are pooled: the success rate and its Wilson interval are over all final-evaluation
episodes of all seeds; costs, coverage and episode lengths are means over seeds.

Cost columns (see :mod:`experiments.studies.compare.grid`): the agent's own demonstrations and
the physics steps of recording them; the demonstrations and physics steps behind the shipped
primitive library (charged to every row: every agent executes its primitives); the env and
physics steps of obtaining the agent (training, or BC's collection of its pairs); their total,
counted once; the wall-clock of obtaining the agent. A cost that is not known reads "unknown",
never 0.
"""

from __future__ import annotations

import csv
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.evaluation import wilson_interval
from agents.registry import AGENT_KINDS
from experiments.studies.errors import StudyError
from grammar.files import write_text_file
from mpgrammar.files import atomic_write

TABLE_HEADER = (
    "agent",
    "task",
    "demonstrations used (their physics steps)",
    "library: demonstrations (physics steps)",
    "env steps used",
    "physics steps used",
    "total physics steps",
    "wall-clock (s)",
    "success ± 95% CI",
    "distinct successful sequences / language size",
    "mean episode length",
)
CSV_FIELDS = (
    "agent",
    "task",
    "seeds",
    "demonstrations",
    "demonstration_sequences",
    "demonstration_physics_steps",
    "library_demonstrations",
    "library_physics_steps",
    "env_steps",
    "physics_steps",
    "total_physics_steps",
    "wall_clock_s",
    "episodes",
    "successes",
    "success_rate",
    "success_low",
    "success_high",
    "distinct_valid",
    "distinct_successful",
    "language_size",
    "mean_length",
    "mean_return",
)


def aggregate(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (agent, task), seeds pooled, in the order the pairs first appear sorted."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for run in runs:
        groups.setdefault((run["agent"], run["task"]), []).append(run)
    kinds = list(AGENT_KINDS)
    order = sorted(groups, key=lambda key: (key[1], kinds.index(key[0])))
    rows = []
    for agent, task in order:
        group = groups[(agent, task)]
        episodes = sum(r["eval_episodes"] for r in group)
        successes = sum(r["eval_successes"] for r in group)
        low, high = wilson_interval(successes, episodes)
        rows.append(
            {
                "agent": agent,
                "task": task,
                "seeds": len(group),
                "demonstrations": group[0]["demonstrations"],
                "demonstration_sequences": group[0].get("demonstration_sequences"),
                "demonstration_physics_steps": group[0].get("demonstration_physics_steps"),
                "library_demonstrations": group[0].get("library_demonstrations"),
                "library_physics_steps": group[0].get("library_physics_steps"),
                "env_steps": _mean(r["env_steps"] for r in group),
                "physics_steps": _mean(r["physics_steps"] for r in group),
                "total_physics_steps": _known_mean([r.get("total_physics_steps") for r in group]),
                "wall_clock_s": _mean(r["wall_clock_s"] for r in group),
                "episodes": episodes,
                "successes": successes,
                "success_rate": successes / episodes,
                "success_low": low,
                "success_high": high,
                "distinct_valid": _mean(r["eval_distinct_valid"] for r in group),
                "distinct_successful": _mean(r["eval_distinct_successful"] for r in group),
                "language_size": group[0]["eval_language_size"],
                "mean_length": _mean(r["eval_mean_length"] for r in group),
                "mean_return": _mean(r["eval_mean_return"] for r in group),
            }
        )
    return rows


def thresholds(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Env steps each trainable agent needed to reach 90% success, per task (seeds listed)."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for run in runs:
        if AGENT_KINDS[run["agent"]].trainable:
            groups.setdefault((run["agent"], run["task"]), []).append(run)
    rows = []
    for (agent, task), group in sorted(groups.items(), key=lambda item: (item[0][1], item[0][0])):
        steps = [r["steps_to_90"] for r in sorted(group, key=lambda r: r["seed"])]
        reached = [s for s in steps if s is not None]
        rows.append(
            {
                "agent": agent,
                "task": task,
                "seeds": len(steps),
                "reached": len(reached),
                "per_seed": steps,
                "mean_reached": _mean(reached) if reached else None,
                "budget": max(r["env_steps"] for r in group),
            }
        )
    return rows


def _known_mean(values: Sequence[float | None]) -> float | None:
    """The mean, or None when any value is unknown."""
    return None if any(v is None for v in values) else _mean(values)


def _cost(value: float | None) -> str:
    return "unknown" if value is None else _number(value)


def _mean(values: Any) -> float:
    values = list(values)
    return float(statistics.fmean(values)) if values else 0.0


def _number(value: float) -> str:
    return f"{value:,.0f}" if float(value).is_integer() or value >= 100 else f"{value:.1f}"


def markdown_table(rows: Sequence[dict[str, Any]], steps: Sequence[dict[str, Any]]) -> str:
    lines = [
        "| " + " | ".join(TABLE_HEADER) + " |",
        "|" + "|".join("---" for _ in TABLE_HEADER) + "|",
    ]
    for row in rows:
        demonstrations = str(row["demonstrations"])
        sequences = row.get("demonstration_sequences")
        if sequences not in (None, row["demonstrations"]):
            demonstrations += f", cut into {sequences}"
        if row["demonstrations"]:
            demonstrations += f" ({_cost(row.get('demonstration_physics_steps'))})"
        library = (
            f"{_cost(row.get('library_demonstrations'))} "
            f"({_cost(row.get('library_physics_steps'))})"
        )
        cells = [
            row["agent"],
            row["task"],
            demonstrations,
            library,
            _number(row["env_steps"]),
            _number(row["physics_steps"]),
            _cost(row.get("total_physics_steps")),
            f"{row['wall_clock_s']:.1f}",
            f"{row['success_rate']:.2f} [{row['success_low']:.2f}, {row['success_high']:.2f}]"
            f" (n={row['episodes']})",
            f"{_number(row['distinct_valid'])} / {row['language_size']}",
            f"{row['mean_length']:.1f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "| agent | task | env steps to 90% success | seeds reaching it |",
        "|---|---|---|---|",
    ]
    for row in steps:
        if row["mean_reached"] is None:
            value = f"not reached within {row['budget']:,}"
        else:
            per_seed = ", ".join("—" if s is None else f"{s:,}" for s in row["per_seed"])
            value = f"{row['mean_reached']:,.0f} (per seed: {per_seed})"
        lines.append(
            f"| {row['agent']} | {row['task']} | {value} | {row['reached']}/{row['seeds']} |"
        )
    lines += ["", *ratio_lines(steps)]
    return "\n".join(lines) + "\n"


def ratio_lines(steps: Sequence[dict[str, Any]]) -> list[str]:
    """Per task: plain PPO's env steps to 90% over grammar-masked PPO's, or what bounds it."""
    lines = []
    for task in sorted({row["task"] for row in steps}):
        by_agent = {row["agent"]: row for row in steps if row["task"] == task}
        ppo, masked = by_agent.get("ppo"), by_agent.get("grammar-ppo")
        if ppo is None or masked is None:
            continue
        if masked["mean_reached"] is None:
            text = "grammar-ppo did not reach 90%: no ratio"
        elif masked["mean_reached"] == 0:
            ppo_text = (
                f"not reached within {ppo['budget']:,}"
                if ppo["mean_reached"] is None
                else f"{ppo['mean_reached']:,.0f}"
            )
            text = f"grammar-ppo is at 90% before any training (the mask alone); ppo: {ppo_text}"
        elif ppo["mean_reached"] is None:
            text = f"> {ppo['budget'] / masked['mean_reached']:.1f} (ppo did not reach 90%)"
        else:
            text = f"{ppo['mean_reached'] / masked['mean_reached']:.1f}"
        lines.append(f"- {task}: env steps to 90%, ppo / grammar-ppo: {text}")
    return lines


def write_report(
    runs: Sequence[dict[str, Any]],
    out: Path,
    budget: Any,
    wall_clock_s: float,
    failures: Sequence[dict[str, Any]] = (),
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], str]:
    """Write the tables, the per-run CSV, the learning curves (CSV and PNG).

    ``failures`` (jobs that raised) are listed under the tables; their cells are missing.
    """
    rows = aggregate(runs)
    steps = thresholds(runs)
    markdown = markdown_table(rows, steps)
    seeds = sorted({r["seed"] for r in runs})
    markdown += (
        f"\nBudget `{budget.name}`, seeds {seeds}; final evaluation episodes per run as in "
        f"the success column's n over the seeds; total wall-clock {wall_clock_s:.0f} s, "
        "CPU of all jobs "
        f"{sum(r.get('cpu_s', 0.0) for r in runs):.0f} s (longest job "
        f"{max(r.get('cpu_s', 0.0) for r in runs):.0f} s). Success and its interval pool the "
        "episodes of all seeds; the other columns are means per run over the seeds. "
        "The library's recording is charged to every row (every agent executes its "
        "primitives); total physics steps = library recording + the agent's own demonstrations "
        "where they are not the library's + physics steps used.\n"
    )
    for failure in failures:
        markdown += (
            f"\n**FAILED**: {failure['agent']} on {failure['task']}, seed {failure['seed']}: "
            f"{failure['error']}\n"
        )
    write_text_file(out / "comparison.md", markdown, "comparison table")
    _write_csv(out / "comparison.csv", CSV_FIELDS, rows)
    run_fields = [k for k in runs[0] if k != "curve"]
    _write_csv(out / "runs.csv", run_fields, runs)
    curve_rows = [
        {"agent": r["agent"], "task": r["task"], "seed": r["seed"], **point}
        for r in runs
        for point in r["curve"]
    ]
    if curve_rows:
        _write_csv(out / "learning_curves.csv", list(curve_rows[0]), curve_rows)
    plot_learning_curves(runs, out / "learning_curves.png")
    for task in sorted({r["task"] for r in runs}):
        plot_learning_curves([r for r in runs if r["task"] == task], out / f"curves_{task}.png")
    return rows, steps, markdown


def _write_csv(path: Path, fields: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    with atomic_write(path, StudyError, "table") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(fields), extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def plot_learning_curves(runs: Sequence[dict[str, Any]], path: Path) -> None:
    """Success against env steps per task: the trainable agents' mean over seeds, with the range
    over seeds shaded when there are several; the agents that take no env step as horizontal
    lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted({r["task"] for r in runs})
    figure, axes = plt.subplots(1, len(tasks), figsize=(5.5 * len(tasks), 4), squeeze=False)
    for axis, task in zip(axes[0], tasks, strict=True):
        for agent in (name for name, kind in AGENT_KINDS.items() if kind.trainable):
            group = [r for r in runs if r["task"] == task and r["agent"] == agent and r["curve"]]
            if not group:
                continue
            by_step: dict[float, list[float]] = {}
            for run in group:
                for point in run["curve"]:
                    by_step.setdefault(point["env_steps"], []).append(point["success_rate"])
            xs = sorted(by_step)
            seeds = len(group)
            label = agent if seeds == 1 else f"{agent} (mean of {seeds} seeds, range shaded)"
            (line,) = axis.plot(
                xs, [statistics.fmean(by_step[x]) for x in xs], marker="o", label=label
            )
            if seeds > 1:
                low = [min(by_step[x]) for x in xs]
                high = [max(by_step[x]) for x in xs]
                axis.fill_between(xs, low, high, color=line.get_color(), alpha=0.15, linewidth=0)
        others = [name for name, kind in AGENT_KINDS.items() if not kind.trainable]
        for index, agent in enumerate(others):
            finals = [r for r in runs if r["task"] == task and r["agent"] == agent]
            if finals:
                env_steps = statistics.fmean(float(r["env_steps"]) for r in finals)
                axis.axhline(
                    statistics.fmean(float(r["eval_success_rate"]) for r in finals),
                    color="black" if agent == "pcfg" else f"C{3 + index}",
                    linestyle=("--", ":", "-.", (0, (5, 1)), (0, (3, 1, 1, 1)))[index % 5],
                    label=f"{agent} ({finals[0]['demonstrations']} demonstrations, "
                    f"{env_steps:,.0f} env steps)",
                )
        axis.set_title(task)
        axis.set_xlabel("env steps (primitives)")
        axis.set_ylabel("success rate")
        axis.set_ylim(-0.03, 1.03)
        axis.grid(alpha=0.3)
        axis.legend(loc="center right", fontsize=8, framealpha=0.8)
    figure.tight_layout()
    try:
        with atomic_write(path, StudyError, "plot", binary=True) as handle:
            figure.savefig(handle, dpi=120, format="png")
    finally:
        plt.close(figure)
