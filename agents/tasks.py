"""The two tasks as the comparison sees them: env ID, demonstrations, valid language.

The valid language of a task is the set of primitive sequences the scripted demonstrator
executes (``envs.recording.TASK_SEQUENCES``: the four tic-tac-toe turns, the three toolbox
orders); the envs define success without it, so an agent may also succeed otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

from agents.errors import AgentError


@dataclass(frozen=True, slots=True)
class TaskSpec:
    """One task of the comparison.

    Attributes:
        name: ``tictactoe`` or ``toolbox`` (the envs' task names).
        env_id: the registered Gymnasium ID.
        n_demos: demonstrations the PCFG agent learns from (as in the paper: 16 and 3).
    """

    name: str
    env_id: str
    n_demos: int

    @property
    def language(self) -> tuple[tuple[str, ...], ...]:
        """The task's valid primitive sequences."""
        from envs.recording import TASK_SEQUENCES

        return TASK_SEQUENCES[self.name]

    def demonstrations(self) -> list[tuple[str, ...]]:
        """The labelled sequences of the scripted demonstrations, in recording order.

        The demonstrator cycles through the task's sequences (``record_demonstrations``), so
        16 tic-tac-toe demonstrations hold each turn 4 times and 3 toolbox ones each order once.
        """
        language = self.language
        return [language[i % len(language)] for i in range(self.n_demos)]


TASKS: dict[str, TaskSpec] = {
    "tictactoe": TaskSpec("tictactoe", "MPGrammar/TicTacToeTurn-v0", 16),
    "toolbox": TaskSpec("toolbox", "MPGrammar/ToolboxAssembly-v0", 3),
}


def task_for_env(env_id: str) -> TaskSpec | None:
    """The task whose env is ``env_id`` (``envs:`` prefix allowed), or None."""
    bare = env_id.split(":", 1)[-1]
    return next((task for task in TASKS.values() if task.env_id == bare), None)


def get_task(name: str) -> TaskSpec:
    try:
        return TASKS[name]
    except KeyError:
        raise AgentError(f"unknown task {name!r} (choose from {', '.join(TASKS)})") from None
