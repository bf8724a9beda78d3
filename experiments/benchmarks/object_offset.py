"""Benchmark: success of the demonstrated sequences against object offset, v0 and contextual.

For each task, in one run: record demonstrations with the objects jittered by +-8 cm per axis and
each contextual primitive's context (``envs.contexts.record_contextual_demonstrations``), fit
the contextual library, then replay the task's demonstrated sequences (cycling through them)
with every object displaced by 0, 2, 4, 6 and 8 cm from its nominal place in a random direction
(``envs.contexts.ObjectOffsets``), with three libraries in the same situations:

- *v0*: the shipped library (``envs/<task>/data``), non-contextual, learned with +-1 cm jitter;
- *contextual*: the contextual library, each primitive executed in the context the scene
  supplies (the xy of the object it acts on);
- *marginal*: the same contextual library executed without contexts: the wider demonstrations
  alone, to tell the effect of the context from that of the data.

A replay succeeds when the picked stone rests alone in the cell placed on (tic-tac-toe), or the
person took the items in the demonstrated order (toolbox), with no MuJoCo warning.

Usage: part of ``mpgrammar bench primitives``, or
``python -m experiments.benchmarks.object_offset [--episodes N] [--tasks T ...]
[--recording-seed S] [--seed S]``.
"""

from __future__ import annotations

import argparse
import sys
import time

from envs.contexts import (
    fit_contextual_library,
    record_contextual_demonstrations,
    success_against_offset,
)
from envs.registry import get_task
from primitives.library import PrimitiveLibrary

OFFSETS_CM = (0, 2, 4, 6, 8)
TASKS = ("tictactoe", "toolbox")
#: Demonstrations recorded for each task's contextual library: every contextual primitive gets
#: 16 (tic-tac-toe: 2 of the 4 turns pick each stone) or 24 (toolbox: 4 of each kind per
#: assembly).
RECORDING_DEMOS = {"tictactoe": 32, "toolbox": 6}


def measure(
    task: str,
    episodes: int = 20,
    offsets_cm: tuple[float, ...] = OFFSETS_CM,
    recording_seed: int = 0,
    seed: int = 0,
    n_demos: int | None = None,
) -> dict[str, list[int]]:
    """Successes per offset of the v0, contextual and marginal libraries of ``task``.

    Args:
        task: the task.
        episodes: episodes per offset and library.
        offsets_cm: the offsets, cm.
        recording_seed: seeds the recorded demonstrations of the contextual library.
        seed: seeds the offset directions.
        n_demos: demonstrations recorded (default :data:`RECORDING_DEMOS`).

    Returns:
        library label -> successes per offset, out of ``episodes``.
    """
    count = RECORDING_DEMOS[task] if n_demos is None else n_demos
    demos = record_contextual_demonstrations(task, count, recording_seed)
    contextual = fit_contextual_library(task, demos)
    v0 = PrimitiveLibrary.load(get_task(task).library_path)
    libraries = {
        "v0": (v0, False),
        "contextual": (contextual, True),
        "marginal": (contextual, False),
    }
    offsets_m = tuple(0.01 * offset for offset in offsets_cm)
    return success_against_offset(task, libraries, offsets_m, episodes, seed)


def format_table(
    rows: dict[str, dict[str, list[int]]], episodes: int, offsets_cm: tuple[float, ...]
) -> str:
    """A Markdown table of :func:`measure` results: one row per task and library."""
    header = " | ".join(f"{offset:g} cm" for offset in offsets_cm)
    lines = [f"| task | library | {header} |", "|---|---|" + "---|" * len(offsets_cm)]
    for task, results in rows.items():
        for label, counts in results.items():
            cells = " | ".join(f"{count}/{episodes}" for count in counts)
            lines.append(f"| {task} | {label} | {cells} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print the table; ``argv`` are this benchmark's own options (none from the CLI)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20, help="per offset and library")
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS))
    parser.add_argument("--recording-seed", type=int, default=0)
    parser.add_argument("--seed", type=int, default=0, help="seeds the offset directions")
    args = parser.parse_args([] if argv is None else argv)
    start = time.perf_counter()
    rows = {
        task: measure(task, args.episodes, OFFSETS_CM, args.recording_seed, args.seed)
        for task in args.tasks
    }
    print(
        f"Success of the demonstrated sequences against object offset (recording seed "
        f"{args.recording_seed}, directions seed {args.seed}, {args.episodes} episodes per cell, "
        f"{time.perf_counter() - start:.0f} s):\n"
    )
    print(format_table(rows, args.episodes, OFFSETS_CM))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
