"""PPO's settings for a training budget: a task's settings over
:data:`agents.gating.DEFAULT_PPO_KWARGS`, the rollout fitted to the budget.

Where the tuned settings live. Each task's tuned PPO settings are a table of the study that
tuned them in the task's physics-free twin: ``experiments/studies/twins/settings.toml`` (read by
``experiments.studies.twins.tuning.tuned_ppo_kwargs``), beside the grid and the measurements that
chose them. Whoever trains passes a task's settings in (``ppo_defaults`` of
:func:`agents.training.train_gating`, ``agents.twin_training.train_in_twin`` and
``agents.registry.BuildRequest``): ``mpgrammar train`` and ``twin-train`` take the task's tuned
ones as their default, and ``compare`` gives them to its PPO rows. The arrows say why: agents/
may not import experiments/, and the agents are the library that takes hyper-parameters as
arguments (as SB3 does), while the studies keep the values they measured (as
rl-baselines3-zoo keeps one hyper-parameter file per algorithm, keyed by env, and its
``train.py`` passes them in). What every PPO training needs stays here: fitting a rollout to the
budget (:func:`fitted_ppo_kwargs`). ``n_steps`` here is the rollout of one update over all
training envs, as in ``DEFAULT_PPO_KWARGS``; training splits it among its envs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from agents.gating import DEFAULT_PPO_KWARGS

MIN_UPDATES = 10
"""A budget gets at least this many PPO updates: :func:`fitted_ppo_kwargs` shortens a tuned
rollout that a short budget (the physics comparisons' 2-20 thousand decisions) would fit only
a few times into."""
ROLLOUT_QUANTUM = 64


def fitted_ppo_kwargs(
    settings: Mapping[str, Any] | None = None, steps: int | None = None
) -> dict[str, Any]:
    """The defaults with ``settings`` (a task's, e.g. its tuned ones) over them; with a budget of
    ``steps`` decisions, a rollout (``n_steps``) longer than ``steps / MIN_UPDATES`` is cut to
    that (in multiples of 64, at least the defaults' 128), and the minibatch to at most the
    rollout.
    """
    fitted = {**DEFAULT_PPO_KWARGS, **(settings or {})}
    if steps is not None:
        rollout = (steps // MIN_UPDATES) // ROLLOUT_QUANTUM * ROLLOUT_QUANTUM
        floor = int(DEFAULT_PPO_KWARGS["n_steps"])
        fitted["n_steps"] = min(int(fitted["n_steps"]), max(floor, rollout))
        fitted["batch_size"] = min(int(fitted["batch_size"]), fitted["n_steps"])
    return fitted
