"""PPO's settings per task: :data:`agents.gating.DEFAULT_PPO_KWARGS` with the task's tuned
values (tuned once per task in its physics-free twin, ``agents.twin_training``).

:data:`TUNED_PPO_KWARGS` is the table; :func:`task_ppo_kwargs` is what training reads.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from agents.gating import DEFAULT_PPO_KWARGS

TUNED_PPO_KWARGS: Mapping[str, Mapping[str, Mapping[str, Any]]] = MappingProxyType({})
"""Task name -> agent kind -> the settings that differ from ``DEFAULT_PPO_KWARGS``."""


def task_ppo_kwargs(task: str | None, kind: str) -> dict[str, Any]:
    """The PPO settings of ``kind`` on ``task``: the defaults with the task's tuned values
    (``task`` None, or a task or kind without tuned values: the defaults)."""
    tuned = TUNED_PPO_KWARGS.get(task or "", {}).get(kind, {})
    return {**DEFAULT_PPO_KWARGS, **tuned}


TUNING_GRID: tuple[Mapping[str, Any], ...] = (
    {"n_steps": 256, "batch_size": 256, "learning_rate": 3e-4, "ent_coef": 0.01},
    {"n_steps": 256, "batch_size": 256, "learning_rate": 1e-3, "ent_coef": 0.01},
    {"n_steps": 256, "batch_size": 256, "learning_rate": 3e-4, "ent_coef": 0.05},
)
"""The grid tuned over in each task's twin (``agents.twin_training.tune_in_twin``), with 8
twin copies per rollout (``n_steps`` is per env: 2048 decisions per update): the learning rate
and the entropy bonus, PPO's two most sensitive settings on sparse-reward tasks, around SB3's
defaults; the other settings are :data:`agents.gating.DEFAULT_PPO_KWARGS`."""
