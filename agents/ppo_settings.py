"""PPO's settings per task: :data:`agents.gating.DEFAULT_PPO_KWARGS` with the values tuned
once per task in its physics-free twin (``agents.twin_training.tune_in_twin`` over
:data:`TUNING_GRID`; ``mpgrammar twin-tune``).

:data:`TUNED_PPO_KWARGS` is the table; :func:`task_ppo_kwargs` is what training reads
(``agents.training.train_gating`` uses the settings of the env's task, physics or twin, for
every PPO kind). ``n_steps`` here is the rollout of one update over all training envs, as in
``DEFAULT_PPO_KWARGS``; training splits it among its envs.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from agents.gating import DEFAULT_PPO_KWARGS

TUNING_GRID: tuple[Mapping[str, Any], ...] = (
    {"n_steps": 2048, "batch_size": 256, "learning_rate": 3e-4, "ent_coef": 0.01},
    {"n_steps": 2048, "batch_size": 256, "learning_rate": 1e-3, "ent_coef": 0.01},
    {"n_steps": 2048, "batch_size": 256, "learning_rate": 3e-4, "ent_coef": 0.05},
)
"""The grid tuned over in each task's twin: 2048 decisions per update (8 twin copies of 256
steps), minibatches of 256, and the learning rate and the entropy bonus, PPO's most sensitive
settings on sparse-reward tasks, around SB3's defaults; the other settings (10 epochs,
gamma 0.99, GAE lambda 0.95) are :data:`agents.gating.DEFAULT_PPO_KWARGS`. (The defaults' own
rollout of 128 decisions is not in the grid: it makes PPO collapse to a never-succeeding policy
in the tic-tac-toe twin for some seeds, and costs 16x the updates per decision.)"""

TUNED_PPO_KWARGS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        # Decisions to 90% in the twin per setting of TUNING_GRID (seed 0; plain PPO on
        # tic-tac-toe, MaskablePPO on the toolbox and the kitchen, where plain PPO did not get
        # there within the time; runs/twin/tune/<task>-<kind>/tuning.csv, README "PPO in the
        # physics-free twins"): tic-tac-toe 28,672 / 20,480 / 28,672; toolbox 49,152 /
        # 28,672 / (see README); kitchen 24,576 / 16,384 / 28,672.
        "tictactoe": TUNING_GRID[1],
        "toolbox": TUNING_GRID[1],
        "kitchen": TUNING_GRID[1],
    }
)
"""Task name -> the setting of :data:`TUNING_GRID` that reached 90% success in the task's twin
in the fewest decisions: on all three tasks the larger learning rate (1e-3)."""


MIN_UPDATES = 10
"""A budget gets at least this many PPO updates: :func:`task_ppo_kwargs` shortens a tuned
rollout that a short budget (the physics comparisons' 2-20 thousand decisions) would fit only
a few times into."""
ROLLOUT_QUANTUM = 64


def task_ppo_kwargs(task: str | None, steps: int | None = None) -> dict[str, Any]:
    """The PPO settings on ``task``: the defaults with the task's tuned values (``task`` None,
    or a task without tuned values: the defaults).

    With a budget of ``steps`` decisions, a tuned rollout (``n_steps``) longer than
    ``steps / MIN_UPDATES`` is cut to that (in multiples of 64, at least the defaults' 128),
    and the minibatch to at most the rollout.
    """
    settings = {**DEFAULT_PPO_KWARGS, **TUNED_PPO_KWARGS.get(task or "", {})}
    if steps is not None:
        fitted = (steps // MIN_UPDATES) // ROLLOUT_QUANTUM * ROLLOUT_QUANTUM
        floor = int(DEFAULT_PPO_KWARGS["n_steps"])
        settings["n_steps"] = min(int(settings["n_steps"]), max(floor, fitted))
        settings["batch_size"] = min(int(settings["batch_size"]), settings["n_steps"])
    return settings
