"""The README's ``docs/twin_curves.png``: success in the twins against decisions, every run.

    python -m experiments.twin_curves --out docs/twin_curves.png [DIR ...]

draws one panel per task (the v0 tasks in the first row, the v1 tasks in the second), one line
per ``twin-train`` run labelled by agent, setting and seed (read from the folder name, checked
against its ``summary.json``: ``agents.twin_runs``), and a dashed line at 0.9. Without DIRs it
draws every ``docs/twin/*/`` folder that holds a ``learning_curve.csv``; a DIR named on the
command line without one is an error (exit status 2), not skipped, so that a figure never
silently lacks a run it was asked for.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

DEFAULT_RUNS = "docs/twin/*/learning_curve.csv"


def main(argv: list[str] | None = None) -> int:
    from agents.errors import AgentError
    from agents.twin_runs import curve_panels, read_twin_curve
    from experiments.cli_checks import positive_int
    from experiments.plots import plot_learning_curves
    from grammar.errors import GrammarError

    parser = argparse.ArgumentParser(prog="python -m experiments.twin_curves")
    parser.add_argument("--out", required=True, metavar="PNG", help="the figure to write")
    parser.add_argument(
        "runs", nargs="*", metavar="DIR", help=f"twin-train run folders (default: {DEFAULT_RUNS})"
    )
    parser.add_argument(
        "--columns", type=positive_int, default=3, help="panels per row (default 3)"
    )
    args = parser.parse_args(argv)
    folders = [Path(d) for d in args.runs] or sorted(p.parent for p in Path().glob(DEFAULT_RUNS))
    try:
        if not folders:
            raise AgentError(f"no run folders given and none match {DEFAULT_RUNS}")
        curves = [read_twin_curve(folder) for folder in folders]
        panels = curve_panels(curves)
        plot_learning_curves(panels, args.out, columns=min(args.columns, len(panels)))
    except (AgentError, GrammarError) as error:
        print(f"twin_curves: {error}", file=sys.stderr)
        return 2
    print(f"written: {args.out} ({len(curves)} runs, {len(panels)} tasks)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
