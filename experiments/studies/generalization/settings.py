"""The generalisation study's settings, as data in ``settings.toml`` beside this module: a run's
default counts, seeds, episodes and induction iterations, the agents whose language is sampled
from rollouts, and the series of the README's tic-tac-toe v1 table (the run folders it reads).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

from experiments.studies.errors import StudyError
from experiments.studies.settings import read_settings, settings_value

SETTINGS_FILE = Path(__file__).with_name("settings.toml")


@dataclass(frozen=True, slots=True)
class TableSeries:
    """One row of the v1 table: an agent read from two runs under the results folder.

    Attributes:
        label: the row's label (``pcfg (mdl)``).
        language: the run folder of its languages (``""``: from its physics rollouts, the
            ``physics`` run's).
        agent: the agent kind read from the runs.
        physics: the run folder of its physics episodes.
    """

    label: str
    language: str
    agent: str
    physics: str


@dataclass(frozen=True, slots=True)
class TableSettings:
    """The v1 table: its counts, its series, and the run whose replay rows give the share of
    distinct demonstrations among the valid sentences."""

    counts: tuple[int, ...]
    demonstrated_share: str
    series: tuple[TableSeries, ...]


@dataclass(frozen=True, slots=True)
class GeneralizationSettings:
    """The generalisation study's settings (``settings.toml``).

    Attributes:
        counts: default numbers of demonstrations.
        seeds: default seeds.
        episodes: default physics episodes per agent, count and seed.
        induction_iterations: default MCMC iterations of the pcfg induction.
        rollout_agents: agents whose language is sampled from their physics rollouts.
        v1_table: the README's tic-tac-toe v1 table.
    """

    counts: tuple[int, ...]
    seeds: int
    episodes: int
    induction_iterations: int
    rollout_agents: tuple[str, ...]
    v1_table: TableSettings


def read_generalization_settings(path: Path = SETTINGS_FILE) -> GeneralizationSettings:
    """The generalisation settings in ``path``.

    Raises:
        StudyError: the file is not a settings file of this shape (naming the table at fault).
    """
    data = dict(read_settings(path))
    table = dict(data.pop("v1_table", {}))
    if not isinstance(table.get("series"), list):
        raise StudyError(f"{path} [v1_table]: no [[v1_table.series]] rows")
    series = tuple(
        settings_value(TableSeries, row, f"{path} [[v1_table.series]] {index + 1}")
        for index, row in enumerate(table.pop("series"))
    )
    v1_table = settings_value(TableSettings, table, f"{path} [v1_table]", series=series)
    return settings_value(GeneralizationSettings, data, str(path), v1_table=v1_table)


@cache
def generalization_settings() -> GeneralizationSettings:
    """The shipped settings (:data:`SETTINGS_FILE`), read once."""
    return read_generalization_settings()
