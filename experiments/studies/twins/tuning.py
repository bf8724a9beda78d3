"""PPO tuned in a task's physics-free twin: one twin run per setting of a grid, the best
setting, and the table of the setting each task takes.

The grid and the table are the study's settings (``settings.toml`` beside this module, with the
decisions to 90% that chose each entry). :func:`tuned_ppo_kwargs` is what every PPO training
takes by default: ``mpgrammar train`` and ``twin-train`` pass it to ``agents.training``, and the
comparison gives it to its PPO rows (why the table lives here and not in ``agents``:
:mod:`agents.ppo_settings`). A twin run is ``agents.twin_training.train_in_twin``.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import MappingProxyType
from typing import Any

from agents.gating import DEFAULT_PPO_KWARGS
from agents.twin_training import TwinRun, train_in_twin
from envs.registry import task_for_env
from experiments.studies.errors import StudyError
from experiments.studies.settings import read_settings, task_table

SETTINGS_FILE = Path(__file__).with_name("settings.toml")
TUNING_FILE = "tuning.csv"


@dataclass(frozen=True, slots=True)
class TuningSettings:
    """The twin-tuning study's settings (``settings.toml``).

    Attributes:
        grid: the PPO settings tuned over (overrides of ``agents.gating.DEFAULT_PPO_KWARGS``).
        tuned: task name -> the index in ``grid`` of the setting the task takes.
    """

    grid: tuple[Mapping[str, Any], ...]
    tuned: Mapping[str, int]


def read_tuning_settings(path: Path = SETTINGS_FILE) -> TuningSettings:
    """The twin-tuning settings in ``path``.

    Raises:
        StudyError: no grid of PPO settings, a tuned entry that is not a setting of the grid,
            or a key that names no registered task.
    """
    data = dict(read_settings(path))
    unknown = sorted(set(data) - {"grid", "tuned"})
    if unknown:
        raise StudyError(f"{path}: unknown key {unknown[0]!r} (grid, tuned)")
    grid = data.get("grid")
    if not isinstance(grid, list) or not all(isinstance(s, dict) for s in grid) or not grid:
        raise StudyError(f"{path}: grid must be a list of PPO settings (inline tables)")
    for index, setting in enumerate(grid):
        foreign = sorted(set(setting) - set(DEFAULT_PPO_KWARGS))
        if foreign:
            raise StudyError(f"{path}: grid setting {index}: {foreign[0]!r} is not a PPO setting")
    tuned = task_table(data.get("tuned", {}), f"{path} [tuned]")
    for task, index in tuned.items():
        if not isinstance(index, int) or not 0 <= index < len(grid):
            raise StudyError(f"{path} [tuned]: {task} = {index!r} is not a setting of the grid")
    return TuningSettings(
        tuple(MappingProxyType(dict(s)) for s in grid), MappingProxyType(dict(tuned))
    )


@cache
def tuning_settings() -> TuningSettings:
    """The shipped settings (:data:`SETTINGS_FILE`), read once."""
    return read_tuning_settings()


def tuned_ppo_kwargs(task: str | None) -> dict[str, Any]:
    """The PPO settings ``task`` takes (its setting of the grid), ``{}`` for ``None`` or a task
    without an entry: what a training passes as ``ppo_defaults`` (the defaults below them)."""
    settings = tuning_settings()
    index = settings.tuned.get(task or "")
    return {} if index is None else dict(settings.grid[index])


def tuned_ppo_kwargs_for_env(env_id: str) -> dict[str, Any]:
    """:func:`tuned_ppo_kwargs` of the task whose env or twin is ``env_id`` (``{}``: no task)."""
    task = task_for_env(env_id)
    return tuned_ppo_kwargs(task.name if task is not None else None)


def tune_in_twin(
    task: str,
    kind: str,
    steps: int,
    seed: int,
    out_dir: str | Path,
    grid: Sequence[Mapping[str, Any]] | None = None,
    eval_every: int = 2048,
    eval_episodes: int = 50,
) -> list[TwinRun]:
    """One twin run per setting of ``grid`` (overrides of the task's tuned PPO settings; default:
    the settings' grid), each in ``out_dir/<i>/``; writes ``out_dir/tuning.csv`` (one row per
    setting, as it goes).

    The best setting is the one with the fewest decisions to 90% (:func:`best_setting`).
    """
    chosen = tuning_settings().grid if grid is None else grid
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    keys = sorted({key for setting in chosen for key in setting})
    fields = ["setting", *keys, "decisions_to_90", "env_steps", "final_success", "wall_clock_s"]
    with (out / TUNING_FILE).open("w", newline="", encoding="utf-8") as handle:
        csv.writer(handle).writerow(fields)
    runs = []
    for index, setting in enumerate(chosen):
        run = train_in_twin(
            task,
            kind,
            steps,
            seed,
            out / str(index),
            eval_every=eval_every,
            eval_episodes=eval_episodes,
            ppo_kwargs=dict(setting),
            ppo_defaults=tuned_ppo_kwargs(task),
        )
        runs.append(run)
        row = [index, *(setting.get(key, "") for key in keys)]
        row += [run.decisions_to_90 or "", run.env_steps, run.twin.success_rate]
        row += [round(run.wall_clock_s, 1)]
        with (out / TUNING_FILE).open("a", newline="", encoding="utf-8") as handle:
            csv.writer(handle).writerow(row)
    return runs


def best_setting(runs: Sequence[TwinRun]) -> int:
    """The index of the run with the fewest decisions to 90% (ties and runs that never got
    there: the higher final success in the twin, then the earlier setting).

    Raises:
        StudyError: no runs.
    """
    if not runs:
        raise StudyError("best_setting: no runs")

    def key(index: int) -> tuple[float, float, int]:
        run = runs[index]
        reached = run.decisions_to_90 if run.decisions_to_90 is not None else float("inf")
        return (reached, -run.twin.success_rate, index)

    return min(range(len(runs)), key=key)
