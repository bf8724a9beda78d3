"""PPO in a task's physics-free twin: decisions to 90% success, and the policy in physics.

The twin (``envs.symbolic``; ``MPGrammar/<Task>Symbolic-vN``) has the task's own masks,
rewards and observation space, and a primitive costs microseconds there instead of a second of
physics, so PPO can be given up to 10^6 decisions. Its decisions-to-90% bound PPO's sample
cost in physics from below: every twin primitive does what its name says, while in physics a
grasp can slip and the physical observation entries vary, so a policy cannot need fewer
decisions in physics than in the twin.

:func:`train_in_twin` trains with :func:`agents.training.train_gating` on the twin (stopping at
the first evaluation with success >= 0.9 unless told not to), writes the learning curve and a
``summary.json``, and evaluates the trained policy in physics through
:class:`envs.symbolic.SymbolicObservation` (the physics env's observation with the entries the
twin leaves at 0 zeroed, so the policy sees what it was trained on). The studies of these runs
(the tuning grid, the tuned settings, the figure of every run) are
``experiments.studies.twins``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from agents.errors import AgentError
from agents.evaluation import EvaluationResult, evaluate_agent
from agents.gating import GatingAgent
from agents.ppo_settings import fitted_ppo_kwargs
from agents.training import EVAL_SEED_OFFSET, TrainingResult, train_gating
from envs.registry import TaskSpec, get_task, make_env
from envs.symbolic import SymbolicObservation
from mpgrammar.files import atomic_write

TWIN_KINDS = ("ppo", "maskable-ppo")
"""The PPO kinds trained in the twin (``grammar-ppo`` needs a grammar induced from
demonstrations; its cost is measured by ``compare``)."""
SUMMARY_FILE = "summary.json"
TWIN_N_ENVS = 8
"""Twin copies stepped together in one process (SB3's ``DummyVecEnv``): a twin step costs
microseconds, so batching the policy's forward passes over 8 envs is what speeds a rollout up,
and worker processes would only add IPC."""
PHYSICS_SEED_OFFSET = 2_000_000  # physics evaluation seeds differ from the twin's


@dataclass(frozen=True, slots=True)
class TwinRun:
    """One PPO run in a task's twin, and its policy's evaluation in physics.

    Attributes:
        task, kind, seed: what was trained.
        budget: the training budget in decisions (env steps).
        decisions_to_90: env steps of the first evaluation with success >= 0.9, or None.
        env_steps: decisions spent in training (less than ``budget`` when it stopped at 90%).
        wall_clock_s: training seconds, evaluations included.
        ppo_kwargs: the PPO settings used (the task's, with overrides; ``n_steps`` over all
            training envs).
        twin: the last evaluation in the twin.
        physics: the evaluation in physics, or None when not asked for.
        training: the training result (agent and curve).
    """

    task: str
    kind: str
    seed: int
    budget: int
    decisions_to_90: int | None
    env_steps: int
    wall_clock_s: float
    ppo_kwargs: dict[str, Any]
    twin: EvaluationResult
    physics: EvaluationResult | None
    training: TrainingResult

    def summary(self) -> dict[str, Any]:
        """The run as plain JSON data (``summary.json``)."""
        return {
            "task": self.task,
            "kind": self.kind,
            "seed": self.seed,
            "budget": self.budget,
            "decisions_to_90": self.decisions_to_90,
            "env_steps": self.env_steps,
            "wall_clock_s": round(self.wall_clock_s, 3),
            "ppo_kwargs": self.ppo_kwargs,
            "twin": asdict(self.twin),
            "physics": None if self.physics is None else asdict(self.physics),
        }


def _with_twin(task: str) -> TaskSpec:
    """The task called ``task``, which has a twin (``TaskSpec.twin_env_id``).

    Raises:
        EnvError: unknown task.
        AgentError: the task has no twin.
    """
    spec = get_task(task)
    if not spec.twin_env_id:
        raise AgentError(f"task {task!r} has no physics-free twin")
    return spec


def physics_env_for_twin_policy(task: str) -> gym.Env:
    """The task's physics env as a twin-trained policy sees it (:class:`SymbolicObservation`)."""
    spec = _with_twin(task)
    twin = make_env(spec.twin_env_id)
    fields = twin.unwrapped.symbolic_fields
    twin.close()
    return SymbolicObservation(make_env(spec.env_id, **dict(spec.env_kwargs)), fields)


def evaluate_in_physics(
    agent: GatingAgent, task: str, episodes: int, seed: int
) -> EvaluationResult:
    """A twin-trained agent's success in physics over ``episodes`` reset seeds from ``seed``."""
    env = physics_env_for_twin_policy(task)
    try:
        return evaluate_agent(agent, env, episodes, seed, language=get_task(task).language)
    finally:
        env.close()


def train_in_twin(
    task: str,
    kind: str,
    steps: int,
    seed: int,
    out_dir: str | Path,
    eval_every: int = 2048,
    eval_episodes: int = 50,
    ppo_kwargs: dict[str, Any] | None = None,
    physics_episodes: int = 0,
    stop_on_success: bool = True,
    progress_bar: bool = False,
    n_envs: int = TWIN_N_ENVS,
    ppo_defaults: Mapping[str, Any] | None = None,
) -> TwinRun:
    """Train ``kind`` in ``task``'s twin for up to ``steps`` decisions; evaluate it in physics.

    Writes ``out_dir/learning_curve.csv`` (``agents.training.CURVE_FIELDS``), ``out_dir/agent/``
    and ``out_dir/summary.json`` (:meth:`TwinRun.summary`).

    Args:
        task: a registered task with a twin.
        kind: ``ppo`` or ``maskable-ppo``.
        steps: the budget in decisions.
        seed: seeds the model and the training resets.
        out_dir: where to write.
        eval_every: decisions between evaluations in the twin (the resolution of
            ``decisions_to_90``).
        eval_episodes: episodes per evaluation in the twin.
        ppo_kwargs: overrides of ``ppo_defaults`` (``n_steps`` is the rollout of one update
            over all ``n_envs`` envs).
        physics_episodes: episodes of the physics evaluation at the end (0: none).
        stop_on_success: stop at the first evaluation after the one at 0 decisions with
            success >= 0.9.
        progress_bar: show a progress bar over decisions.
        n_envs: twin copies in the training ``DummyVecEnv`` (``n_steps`` is per env).
        ppo_defaults: the task's PPO settings (``twin-train`` gives its tuned ones), fitted to
            ``steps`` (``agents.ppo_settings``); None: the defaults.

    Raises:
        AgentError: a kind other than ``ppo``/``maskable-ppo``, or a task without a twin.
    """
    if kind not in TWIN_KINDS:
        raise AgentError(f"twin training trains {' or '.join(TWIN_KINDS)}, not {kind!r}")
    env_id = _with_twin(task).twin_env_id
    settings = {**fitted_ppo_kwargs(ppo_defaults, steps), **(ppo_kwargs or {})}
    per_env = {**settings, "n_steps": max(1, int(settings["n_steps"]) // n_envs)}
    out = Path(out_dir)
    trained = train_gating(
        kind,
        env_id,
        steps,
        seed,
        out,
        eval_every=eval_every,
        eval_episodes=eval_episodes,
        progress_bar=progress_bar,
        tensorboard=False,
        ppo_kwargs=per_env,
        stop_on_success=stop_on_success,
        n_envs=n_envs,
        vec_env="dummy",
    )
    physics = None
    if physics_episodes > 0:
        physics_seed = PHYSICS_SEED_OFFSET + EVAL_SEED_OFFSET + 1000 * seed
        physics = evaluate_in_physics(trained.agent, task, physics_episodes, physics_seed)
    run = TwinRun(
        task=task,
        kind=kind,
        seed=seed,
        budget=steps,
        decisions_to_90=trained.steps_to_threshold,
        env_steps=trained.env_steps,
        wall_clock_s=trained.wall_clock_s,
        ppo_kwargs=settings,
        twin=trained.final,
        physics=physics,
        training=trained,
    )
    with atomic_write(out / SUMMARY_FILE, AgentError, "twin-training summary") as handle:
        handle.write(json.dumps(run.summary(), indent=2) + "\n")
    return run
