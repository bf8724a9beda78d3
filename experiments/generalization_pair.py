"""Two agents of ``mpgrammar generalization`` runs side by side, and several runs in one plot.

    python -m experiments.generalization_pair \\
        --first results/lang/pcfg:pcfg --second results/lang:replay \\
        --physics-first results/physics:pcfg --physics-second results/physics:replay

prints, per number of demonstrations, the ratio of the first agent's mean recall to the
second's (with its range over seeds), the first's precision and the difference of their success
rates with Newcombe's paired 95% interval over the episodes both ran on the same reset seeds
(``agents.generalization_report.paired_comparison``).
``--plot OUT.png --series LABEL=DIR:AGENT[+DIR:AGENT] ...`` draws the runs' summaries in one
figure (each series relabelled, e.g. ``pcfg (mdl)``; its success from the run after ``+`` if
given).
A run is a ``generalization --out`` directory; its rows are read back from ``runs/*.json``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any


def _rows(spec: str) -> list[dict[str, Any]]:
    """The rows of ``DIR:AGENT`` (a run directory and one of its agents)."""
    from agents.errors import AgentError
    from agents.generalization_report import read_runs

    directory, _, agent = spec.rpartition(":")
    if not directory or not agent:
        raise AgentError(f"expected DIR:AGENT, got {spec!r}")
    rows = [r for r in read_runs(Path(directory)) if r["agent"] == agent]
    if not rows:
        raise AgentError(f"no {agent!r} rows in {directory}/runs")
    return rows


def main(argv: list[str] | None = None) -> int:
    from agents.errors import AgentError
    from agents.generalization_report import (
        markdown_comparison,
        paired_comparison,
        plot_generalization,
        summarise,
    )

    parser = argparse.ArgumentParser(prog="python -m experiments.generalization_pair")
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
    nan = math.nan
    try:
        if args.first and args.second:
            first, second = _rows(args.first), _rows(args.second)
            table = paired_comparison(
                first,
                second,
                _rows(args.physics_first) if args.physics_first else None,
                _rows(args.physics_second) if args.physics_second else None,
            )
            names = (args.first.rpartition(":")[2], args.second.rpartition(":")[2])
            print(markdown_comparison(table, *names, ratio_target=args.ratio_target), end="")
        if args.plot:
            summary = []
            for item in args.series:
                label, _, spec = item.partition("=")
                language, _, physics = spec.partition("+")
                rows = summarise([{**row, "agent": label} for row in _rows(language)])
                if physics:  # success from another run (e.g. fewer seeds in physics)
                    measured = {
                        row["demos"]: row
                        for row in summarise([{**r, "agent": label} for r in _rows(physics)])
                    }
                    for row in rows:
                        other = measured.get(row["demos"])
                        for key in ("episodes", "successes", "success"):
                            row[key] = other[key] if other else (0 if key != "success" else nan)
                        for key in ("success_low", "success_high"):
                            row[key] = other[key] if other else nan
                summary += rows
            plot_generalization(summary, Path(args.plot), args.title)
            print(f"written: {args.plot}")
    except AgentError as error:
        print(f"generalization_pair: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
