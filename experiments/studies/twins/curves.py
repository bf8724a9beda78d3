"""The README's ``docs/twin_curves.png``: success in the twins against decisions, every run.

    python -m experiments.studies.twins.curves --out docs/twin_curves.png [DIR ...]

draws one panel per task (the v0 tasks in the first row, the v1 tasks in the second), one line
per ``twin-train`` run labelled by agent, setting and seed, and a dashed line at 0.9. Without
DIRs it draws every ``docs/twin/*/`` folder that holds a ``learning_curve.csv``; a DIR named on
the command line without one is an error (exit status 2), not skipped, so that a figure never
silently lacks a run it was asked for.

A run folder is named ``<task>-<agent>-setting<N>-seed<S>[-<note>]`` (``docs/twin/``, e.g.
``tictactoe-v1-maskable-ppo-setting1-seed0`` or ``tictactoe-maskable-ppo-setting3-seed0-1env``):
the setting is in the name only (``summary.json`` holds the PPO arguments, not the setting's
number). It holds ``learning_curve.csv`` (``agents.training.CURVE_FIELDS``) and, for a run that
finished, ``summary.json``, whose task, agent and seed must agree with the name.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from agents.twin_training import SUMMARY_FILE, TWIN_KINDS
from envs.registry import tasks
from experiments.studies.errors import StudyError

CURVE_FILE = "learning_curve.csv"
DEFAULT_RUNS = "docs/twin/*/learning_curve.csv"
"""The runs drawn when none are named: the README's (``docs/twin/``)."""
_RUN_NAME = re.compile(
    r"(?P<task>.+?)-(?P<agent>maskable-ppo|ppo)-setting(?P<setting>\d+)-seed(?P<seed>\d+)"
    r"(?:-(?P<note>.+))?"
)


@dataclass(frozen=True, slots=True)
class TwinCurve:
    """One run's learning curve in a twin.

    Attributes:
        task: the task name (``tictactoe-v1``).
        agent: ``ppo`` or ``maskable-ppo``.
        setting: the PPO setting's number (the grid of ``experiments.studies.twins.tuning``).
        seed: the training seed.
        note: what else the folder name says (``1env``), or "".
        rows: the ``learning_curve.csv`` rows, numbers as floats.
    """

    task: str
    agent: str
    setting: int
    seed: int
    note: str
    rows: tuple[dict[str, float], ...]

    @property
    def label(self) -> str:
        """``agent setting N seed S`` and the note, e.g. ``ppo setting 1 seed 0``."""
        label = f"{self.agent} setting {self.setting} seed {self.seed}"
        return f"{label} ({self.note})" if self.note else label


def read_twin_curve(directory: str | Path) -> TwinCurve:
    """The learning curve of the run in ``directory``.

    Raises:
        StudyError: the folder's name is not a run's, it has no ``learning_curve.csv`` or an
            unreadable one, or its ``summary.json`` names another task, agent or seed.
    """
    folder = Path(directory)
    match = _RUN_NAME.fullmatch(folder.name)
    twins = [name for name, spec in tasks().items() if spec.twin_entry_point]
    if match is None or match["task"] not in twins:
        raise StudyError(
            f"{folder}: not a twin run folder (expected <task>-<agent>-setting<N>-seed<S>"
            f"[-<note>], task one of {', '.join(twins)}, agent ppo or maskable-ppo)"
        )
    curve = TwinCurve(
        match["task"],
        match["agent"],
        int(match["setting"]),
        int(match["seed"]),
        match["note"] or "",
        _read_rows(folder / CURVE_FILE),
    )
    summary_path = folder / SUMMARY_FILE
    if summary_path.is_file():
        try:
            summary = json.loads(summary_path.read_text())
            named = (summary["task"], summary["kind"], summary["seed"])
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise StudyError(f"{summary_path}: not a twin run summary ({error})") from None
        if named != (curve.task, curve.agent, curve.seed):
            raise StudyError(
                f"{summary_path}: task, agent, seed {named} disagree with the folder name "
                f"{folder.name!r}"
            )
    return curve


def _read_rows(path: Path) -> tuple[dict[str, float], ...]:
    """The rows of a ``learning_curve.csv``, with numbers."""
    if not path.is_file():
        raise StudyError(f"{path}: no learning curve (the run wrote none, or this is not a run)")
    try:
        with path.open(newline="") as handle:
            rows = tuple(
                {key: float(value) for key, value in row.items()} for row in csv.DictReader(handle)
            )
    except (OSError, ValueError, TypeError) as error:
        raise StudyError(f"{path}: unreadable learning curve ({error})") from None
    if not rows or any(key not in rows[0] for key in ("env_steps", "success_rate")):
        raise StudyError(f"{path}: no env_steps and success_rate rows")
    return rows


def curve_panels(curves: Sequence[TwinCurve]) -> dict[str, dict[str, list[dict[str, float]]]]:
    """The curves as ``experiments.plots.plot_learning_curves`` panels: one per task titled
    ``<task> twin``, the v0 tasks first, each in the registry's order; one line per run, by
    agent, setting, seed."""
    order = list(tasks())

    def version(task: str) -> int:
        return int(tasks()[task].env_id.rpartition("-v")[2])

    panels: dict[str, dict[str, list[dict[str, float]]]] = {}
    for task in sorted({c.task for c in curves}, key=lambda t: (version(t), order.index(t))):
        runs = sorted(
            (c for c in curves if c.task == task),
            key=lambda c: (TWIN_KINDS.index(c.agent), c.setting, c.seed, c.note),
        )
        panels[f"{task} twin"] = {c.label: list(c.rows) for c in runs}
    return panels


def main(argv: list[str] | None = None) -> int:
    """Draw the figure (module docstring); 2 on a folder that is not a run."""
    import matplotlib

    matplotlib.use("Agg")
    from experiments.cli_checks import positive_int
    from experiments.plots import plot_learning_curves
    from grammar.errors import GrammarError

    parser = argparse.ArgumentParser(prog="python -m experiments.studies.twins.curves")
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
            raise StudyError(f"no run folders given and none match {DEFAULT_RUNS}")
        curves = [read_twin_curve(folder) for folder in folders]
        panels = curve_panels(curves)
        plot_learning_curves(panels, args.out, columns=min(args.columns, len(panels)))
    except (StudyError, GrammarError) as error:
        print(f"twins.curves: {error}", file=sys.stderr)
        return 2
    print(f"written: {args.out} ({len(curves)} runs, {len(panels)} tasks)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
