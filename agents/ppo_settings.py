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
    {"n_steps": 128, "batch_size": 64, "learning_rate": 3e-4, "ent_coef": 0.01},
)
"""The grid tuned over in each task's twin (8 twin copies per rollout): settings 0-2 take
2048 decisions per update in minibatches of 256 and vary the learning rate and the entropy
bonus, PPO's most sensitive settings on sparse rewards, around SB3's defaults; setting 3 is
:data:`agents.gating.DEFAULT_PPO_KWARGS` itself (128 decisions per update, minibatches of 64).
The other settings (10 epochs, gamma 0.99, GAE lambda 0.95) are the defaults throughout. The
small rollout learns in the fewest decisions but can collapse: one 1-env MaskablePPO run in the
tic-tac-toe twin (seed 0) went from 16% success to 0% within 4,096 decisions and stayed there
to 50,000, and MaskablePPO with it never succeeded in the final toolbox twin (0.00 at every
evaluation to 147,456 decisions). Training stops at 90%, so a collapse after it is not seen."""

TUNED_PPO_KWARGS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        # Decisions to 90% in the twin for settings 0 / 1 / 2 / 3 of TUNING_GRID (seed 0,
        # evaluations every 4,096 decisions of 50 episodes; plain PPO on tic-tac-toe,
        # MaskablePPO on the kitchen and the toolbox, where plain PPO's runs take 5-50x as
        # many decisions; runs in docs/twin/, README "PPO in the physics-free twins"):
        # tic-tac-toe 28,672 / 20,480 / 28,672 / 12,288; kitchen 24,576 / 16,384 / 28,672 /
        # 8,192; toolbox (its final twin, settings 1 and 3 only) 40,960 / not reached in 147,456
        # (success 0.00 at every evaluation). Tic-tac-toe and the kitchen take setting 1, not 3:
        # with seed 1, setting 3 never passed 0.02 on tic-tac-toe (0.00 from 8,192 to 40,960
        # decisions) and on the kitchen peaked at 0.56 (32,768), then did the 4 subtasks without
        # returning home (0.02 at 126,976), while setting 1 reached 90% at 20,480 and 16,384
        # with both seeds.
        "tictactoe": TUNING_GRID[1],
        "toolbox": TUNING_GRID[1],
        "kitchen": TUNING_GRID[1],
        # Not tuned: the v1 tasks take the setting every v0 task took. With it every v1 twin
        # run reached 90% (seeds 0 / 1: tic-tac-toe v1 20,480 / 20,480 decisions for
        # MaskablePPO, 81,920 / 126,976 for PPO; toolbox v1 32,768 / 45,056 and 53,248 /
        # 155,648; docs/twin/*-v1-*), so no grid was run on them.
        "tictactoe-v1": TUNING_GRID[1],
        "toolbox-v1": TUNING_GRID[1],
    }
)
"""Task name -> the setting of :data:`TUNING_GRID` that reached 90% success in the task's twin
in the fewest decisions (seed 0), unless a second seed showed it collapsing; the v1 tasks,
not tuned, take the v0 tasks' setting."""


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
