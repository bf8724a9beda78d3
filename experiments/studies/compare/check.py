"""CI's check of a comparison table: every cell the budget lists is there, and on every task the
Wilson 95% lower bound of the checked agent's success reaches the task's bar.

The checked agent (``checked_agent``) and each task's bar and agents are the comparison's
settings (``settings.toml``). The checked row is evaluated on ``checked_episodes`` episodes,
enough that one episode more or less does not move a measured success across the bar (see the
README).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from agents.evaluation import wilson_interval
from agents.registry import agent_names
from experiments.studies.compare.settings import CompareSettings, compare_settings


def expected_cells(
    budget: str = "ci",
    task_names: Sequence[str] | None = None,
    settings: CompareSettings | None = None,
) -> set[tuple[str, str]]:
    """The (agent, task) cells ``compare --budget BUDGET`` runs by default: on each compared
    task, the agents its budget lists (every kind when it lists none)."""
    chosen = compare_settings() if settings is None else settings
    cells = set()
    for name in chosen.compared_tasks() if task_names is None else task_names:
        listed = chosen.task_budget(name, budget).agents or agent_names()
        cells |= {(agent, name) for agent in listed}
    return cells


def check_comparison(
    rows: Sequence[dict[str, Any]],
    budget: str = "ci",
    task_names: Sequence[str] | None = None,
    settings: CompareSettings | None = None,
) -> list[str]:
    """CI's check of a comparison table (``comparison.csv`` rows, values as read or as
    written): the problems found, empty when it passes.

    Every cell of :func:`expected_cells` must be there, and on every task the Wilson 95% lower
    bound of the checked agent's success must be at least the task's ``bar``.
    """
    chosen = compare_settings() if settings is None else settings
    checked = chosen.checked_agent
    problems = []
    want = expected_cells(budget, task_names, chosen)
    have = {(str(r["agent"]), str(r["task"])) for r in rows}
    if want - have:
        problems.append(f"missing rows {sorted(want - have)}")
    for row in rows:
        if row["agent"] != checked:
            continue
        successes, episodes = int(row["successes"]), int(row["episodes"])
        low = wilson_interval(successes, episodes)[0]
        bar = chosen.task_budget(str(row["task"]), budget).bar
        if low < bar:
            problems.append(
                f"{checked} on {row['task']}: {successes}/{episodes}, Wilson lower bound "
                f"{low:.3f} < {bar}"
            )
    return problems
