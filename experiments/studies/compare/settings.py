"""The comparison's settings, as data in ``settings.toml`` beside this module: its budgets and,
per task and budget, what it spends there, which agents it compares and CI's bar.

A :class:`Budget` is what a run at one budget (``ci``, ``full``) spends by default; a
:class:`TaskBudget` is what it spends on one task; :meth:`CompareSettings.for_task` joins the
two, every field filled. The tasks compared by default are the tasks the file lists, in the
registry's order. Adding an agent or a budget to the comparison touches only the file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import MappingProxyType

from envs.registry import tasks
from experiments.studies.errors import StudyError
from experiments.studies.settings import read_settings, settings_value, task_table

SETTINGS_FILE = Path(__file__).with_name("settings.toml")


@dataclass(frozen=True, slots=True)
class TaskBudget:
    """What ``compare`` spends on a task at one budget.

    Attributes:
        ppo_steps: training env steps of each PPO variant.
        eval_every: env steps between learning-curve evaluations.
        agents: the agent kinds compared on the task at this budget (empty: every kind).
        final_episodes: final evaluation episodes of every agent on the task (None: the
            budget's own, :class:`Budget`).
        checked_episodes: final evaluation episodes of the checked agent, whose row CI tests
            (None: as ``final_episodes``).
        curve_episodes: episodes per learning-curve evaluation (None: the budget's own).
        bar: CI's check: the Wilson 95% lower bound of the checked agent's success must be at
            least this (``experiments.studies.compare.check.check_comparison``).
    """

    ppo_steps: int
    eval_every: int
    agents: tuple[str, ...] = ()
    final_episodes: int | None = None
    checked_episodes: int | None = None
    curve_episodes: int | None = None
    bar: float = 0.9


@dataclass(frozen=True, slots=True)
class Budget:
    """How much each run of one budget may spend, unless a task says otherwise.

    Attributes:
        name: ``ci`` or ``full``; each task's PPO steps and curve spacing at this budget are
            the task's (:class:`TaskBudget`).
        curve_episodes: episodes per learning-curve evaluation.
        final_episodes: episodes of the final evaluation of every agent.
        seeds: default number of seeds.
        induction_iterations: MCMC iterations of the grammar induction.
        ppo_steps: if set, the PPO steps of every task instead of the task's own (tests).
        eval_every: if set, the curve spacing of every task instead of the task's own.
        checked_episodes: if set, the checked agent's final episodes on every task.
    """

    name: str
    curve_episodes: int
    final_episodes: int
    seeds: int
    induction_iterations: int = 400
    ppo_steps: int | None = None
    eval_every: int | None = None
    checked_episodes: int | None = None


@dataclass(frozen=True, slots=True)
class CompareSettings:
    """The comparison's settings (``settings.toml``).

    Attributes:
        checked_agent: the agent whose row CI checks.
        budgets: budget name -> :class:`Budget`.
        tasks: task name -> budget name -> :class:`TaskBudget`.
    """

    checked_agent: str
    budgets: Mapping[str, Budget]
    tasks: Mapping[str, Mapping[str, TaskBudget]]

    def compared_tasks(self) -> tuple[str, ...]:
        """The tasks ``compare`` runs by default: those with budgets here, in the registry's
        order."""
        return tuple(name for name in tasks() if name in self.tasks)

    def budget(self, name: str) -> Budget:
        """The budget called ``name``.

        Raises:
            StudyError: no such budget.
        """
        try:
            return self.budgets[name]
        except KeyError:
            known = ", ".join(self.budgets)
            raise StudyError(f"unknown budget {name!r} (choose from {known})") from None

    def task_budget(self, task: str, budget: str) -> TaskBudget:
        """What budget ``budget`` spends on ``task``.

        Raises:
            StudyError: the settings give the task no such budget.
        """
        own = self.tasks.get(task, {})
        if budget not in own:
            known = ", ".join(own) or "none"
            raise StudyError(
                f"task {task!r} has no budget {budget!r} in compare's settings ({known})"
            )
        return own[budget]

    def for_task(self, budget: Budget, task: str) -> TaskBudget:
        """The task's budget at ``budget``'s name, every field filled: the task's own values
        where it sets them, else the budget's; ``ppo_steps``, ``eval_every`` and
        ``checked_episodes`` set on ``budget`` override the task's (tests), and stand in for a
        task the settings do not list.

        Raises:
            StudyError: the task has no such budget and ``budget`` sets no PPO steps and curve
                spacing of its own.
        """
        if budget.name in self.tasks.get(task, {}):
            own = self.task_budget(task, budget.name)
        elif budget.ppo_steps is not None and budget.eval_every is not None:
            own = TaskBudget(budget.ppo_steps, budget.eval_every)
        else:
            own = self.task_budget(task, budget.name)  # raises, naming the budgets it has
        final = own.final_episodes if own.final_episodes is not None else budget.final_episodes
        checked = budget.checked_episodes or own.checked_episodes or final
        return TaskBudget(
            ppo_steps=budget.ppo_steps if budget.ppo_steps is not None else own.ppo_steps,
            eval_every=budget.eval_every if budget.eval_every is not None else own.eval_every,
            agents=own.agents,
            final_episodes=final,
            checked_episodes=checked,
            curve_episodes=own.curve_episodes or budget.curve_episodes,
            bar=own.bar,
        )


def read_compare_settings(path: Path = SETTINGS_FILE) -> CompareSettings:
    """The comparison's settings in ``path``.

    Raises:
        StudyError: the file is not a settings file of this shape (naming the table at fault),
            or a task key names no registered task.
    """
    data = dict(read_settings(path))
    unknown = sorted(set(data) - {"checked_agent", "budgets", "tasks"})
    if unknown:
        raise StudyError(f"{path}: unknown key {unknown[0]!r} (checked_agent, budgets, tasks)")
    checked = data.get("checked_agent")
    if not isinstance(checked, str):
        raise StudyError(f"{path}: checked_agent must name an agent")
    budgets = {
        name: settings_value(Budget, table, f"{path} [budgets.{name}]", name=name)
        for name, table in dict(data.get("budgets", {})).items()
    }
    per_task = {}
    for task, by_budget in task_table(data.get("tasks", {}), f"{path} [tasks]").items():
        for name in by_budget:
            if name not in budgets:
                raise StudyError(f"{path} [tasks.{task}.{name}]: no budget {name!r} above")
        per_task[task] = MappingProxyType(
            {
                name: settings_value(TaskBudget, table, f"{path} [tasks.{task}.{name}]")
                for name, table in by_budget.items()
            }
        )
    return CompareSettings(checked, MappingProxyType(budgets), MappingProxyType(per_task))


@cache
def compare_settings() -> CompareSettings:
    """The shipped settings (:data:`SETTINGS_FILE`), read once."""
    return read_compare_settings()
