"""Training a gating agent for a budget of env steps, with a learning curve and its costs.

The learning curve is our own evaluation loop (:func:`agents.evaluation.evaluate_agent`, with
masks for the maskable agents: SB3's plain ``EvalCallback`` would ignore them) run every
``eval_every`` env steps on a separate env, appended to ``learning_curve.csv`` as it goes.
"Env steps to 90%" is the env steps of the first evaluation whose success rate is >= 0.9.

Several envs. ``n_envs > 1`` trains on ``n_envs`` copies of the env through an SB3 ``VecEnv``
(:func:`agents.vec_env.make_vec_env`; by default the grouped workers of
:class:`agents.vec_env.GroupedVecEnv`, one per core). Unless ``ppo_kwargs`` sets ``n_steps``
(SB3's steps per env per rollout), each env collects ``n_steps // n_envs`` steps per rollout, so
an update sees as many transitions as with one env. ``n_envs = 1`` is SB3's ``DummyVecEnv``
over one env, as before. Env and physics steps are counted from the training ``VecEnv``'s step
infos (:class:`VecCostCounter`), in every case.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from agents.evaluation import PHYSICS_STEPS_KEY, EvaluationResult, evaluate_agent
from agents.gating import (
    DEFAULT_PPO_KWARGS,
    GatingAgent,
    configure_torch,
    make_gating_agent,
    wrap_for_kind,
)
from agents.ppo_settings import fitted_ppo_kwargs
from agents.registry import BuildRequest, BuiltAgent, get_agent_kind
from agents.vec_env import make_vec_env
from envs.registry import make_env
from grammar.model import Grammar
from grammar.text import parse_grammar

CURVE_FIELDS = (
    "env_steps",
    "physics_steps",
    "wall_clock_s",
    "success_rate",
    "success_low",
    "success_high",
    "mean_return",
    "mean_length",
)
EVAL_SEED_OFFSET = 1_000_000  # evaluation episodes never reuse a training reset seed
SUCCESS_THRESHOLD = 0.9


class VecCostCounter(VecEnvWrapper):
    """Counts env steps and physics steps (``info["physics_steps"]``) through a ``VecEnv``."""

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self.env_steps = 0
        self.physics_steps = 0

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        self.env_steps += len(infos)
        self.physics_steps += sum(int(info.get(PHYSICS_STEPS_KEY, 0)) for info in infos)
        return obs, rewards, dones, infos


class _MonitoredEnv:
    """``Monitor(wrap_for_kind(make_env(env_id)))``, picklable for the worker processes."""

    def __init__(
        self, env_id: str, kind: str, grammar: Grammar | None, env_kwargs: dict[str, Any]
    ) -> None:
        self.env_id, self.kind, self.grammar, self.env_kwargs = env_id, kind, grammar, env_kwargs

    def __call__(self) -> gym.Env:
        env = make_env(self.env_id, **self.env_kwargs)
        return Monitor(wrap_for_kind(env, self.kind, self.grammar))


@dataclass(frozen=True, slots=True)
class TrainingResult:
    """What :func:`train_gating` spent and reached.

    Attributes:
        agent: the trained agent (also saved under ``out_dir/agent``).
        curve: the learning curve rows (``CURVE_FIELDS``), the first before any training.
        env_steps, physics_steps: spent in training (evaluation not included).
        wall_clock_s: seconds of training, evaluations included.
        steps_to_threshold: env steps of the first evaluation with success >= 0.9, or None.
        final: the evaluation at the end of training.
    """

    agent: GatingAgent
    curve: tuple[dict[str, float], ...]
    env_steps: int
    physics_steps: int
    wall_clock_s: float
    steps_to_threshold: int | None
    final: EvaluationResult


class _LearningCurve(BaseCallback):
    def __init__(self, run: _Run) -> None:
        super().__init__()
        self.run = run

    def _on_training_start(self) -> None:
        self.run.evaluate(0)

    def _on_step(self) -> bool:
        if self.num_timesteps - self.run.last_eval >= self.run.eval_every:
            self.run.evaluate(self.num_timesteps)
            assert self.run.last is not None
            if self.run.stop_on_success and self.run.last.success_rate >= SUCCESS_THRESHOLD:
                return False  # SB3 stops learning when a callback returns False
        return True


@dataclass
class _Run:
    agent: GatingAgent | None
    eval_env: gym.Env
    counter: VecCostCounter
    eval_every: int
    eval_episodes: int
    eval_seed: int
    language: Collection[tuple[str, ...]]
    csv_path: Path
    started: float
    stop_on_success: bool = False
    last_eval: int = -1
    last: EvaluationResult | None = None

    def __post_init__(self) -> None:
        self.rows: list[dict[str, float]] = []
        with self.csv_path.open("w", newline="", encoding="utf-8") as handle:
            csv.writer(handle).writerow(CURVE_FIELDS)

    def evaluate(self, env_steps: int) -> None:
        assert self.agent is not None
        result = evaluate_agent(
            self.agent, self.eval_env, self.eval_episodes, self.eval_seed, language=self.language
        )
        row = {
            "env_steps": env_steps,
            "physics_steps": self.counter.physics_steps,
            "wall_clock_s": round(time.perf_counter() - self.started, 3),
            "success_rate": result.success_rate,
            "success_low": result.success_low,
            "success_high": result.success_high,
            "mean_return": result.mean_return,
            "mean_length": result.mean_length,
        }
        self.rows.append(row)
        with self.csv_path.open("a", newline="", encoding="utf-8") as handle:
            csv.writer(handle).writerow([row[f] for f in CURVE_FIELDS])
        self.last_eval, self.last = env_steps, result


class _Progress(BaseCallback):
    """A tqdm bar over env steps (SB3's own bar needs ``rich``, which we do not require)."""

    def __init__(self, total: int, description: str) -> None:
        super().__init__()
        self.total, self.description = total, description

    def _on_training_start(self) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=self.total, desc=self.description, unit="step")

    def _on_step(self) -> bool:
        self.bar.update(min(self.num_timesteps, self.total) - self.bar.n)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


def training_vec_env(
    kind: str,
    env_id: str,
    grammar: Grammar | None = None,
    n_envs: int = 1,
    vec_env: str = "grouped",
    env_kwargs: dict[str, Any] | None = None,
    num_workers: int = 2,
) -> VecCostCounter:
    """The training envs of :func:`train_gating`: ``n_envs`` monitored copies of the env as the
    agent of ``kind`` sees it, in a ``VecEnv`` (``DummyVecEnv`` for one env, else the
    ``vec_env`` backend of :func:`agents.vec_env.make_vec_env`, ``num_workers`` processes for
    the grouped one), with their costs counted.

    Raises:
        AgentError: an unknown kind or backend, or ``grammar-ppo`` without a grammar (raised in
            this process before any worker starts).
    """
    env_fn = _MonitoredEnv(env_id, kind, grammar, dict(env_kwargs or {}))
    if n_envs > 1:
        env_fn().close()  # a user's error (kind, grammar) raises here, not in a worker
    backend = "dummy" if n_envs == 1 else vec_env
    return VecCostCounter(make_vec_env(env_fn, n_envs, backend, num_workers))


def per_env_ppo_kwargs(
    n_envs: int, ppo_kwargs: dict[str, Any] | None = None, defaults: dict[str, Any] | None = None
) -> dict[str, Any]:
    """``defaults`` (:data:`agents.gating.DEFAULT_PPO_KWARGS` if None) with ``ppo_kwargs`` over
    them and SB3's per-env ``n_steps`` set, unless ``ppo_kwargs`` gives it, to the defaults'
    rollout shared among ``n_envs`` envs."""
    base = dict(DEFAULT_PPO_KWARGS if defaults is None else defaults)
    settings = {**base, **(ppo_kwargs or {})}
    if "n_steps" not in (ppo_kwargs or {}):
        settings["n_steps"] = max(1, int(base["n_steps"]) // n_envs)
    return settings


def training_ppo_kwargs(
    n_envs: int,
    steps: int | None = None,
    ppo_kwargs: dict[str, Any] | None = None,
    ppo_defaults: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """PPO's settings for training with ``n_envs`` envs: ``ppo_defaults`` (the task's, e.g. its
    tuned ones; ``agents.ppo_settings.fitted_ppo_kwargs``, fitted to a budget of ``steps`` if
    given), ``ppo_kwargs`` over them, the rollout shared among the envs
    (:func:`per_env_ppo_kwargs`)."""
    return per_env_ppo_kwargs(n_envs, ppo_kwargs, fitted_ppo_kwargs(ppo_defaults, steps))


def train_gating(
    kind: str,
    env_id: str,
    steps: int,
    seed: int,
    out_dir: str | Path,
    grammar: Grammar | None = None,
    eval_every: int = 500,
    eval_episodes: int = 20,
    language: Collection[tuple[str, ...]] = (),
    progress_bar: bool = False,
    tensorboard: bool = True,
    env_kwargs: dict[str, Any] | None = None,
    ppo_kwargs: dict[str, Any] | None = None,
    n_envs: int = 1,
    vec_env: str = "grouped",
    stop_on_success: bool = False,
    ppo_defaults: Mapping[str, Any] | None = None,
) -> TrainingResult:
    """Train a gating agent for ``steps`` env steps and save it.

    Writes ``out_dir/learning_curve.csv`` (appended at every evaluation), ``out_dir/agent/``
    (the checkpoint at the end) and, when ``tensorboard`` is set, SB3's logs under
    ``out_dir/tensorboard``.

    Args:
        kind: ``ppo``, ``maskable-ppo`` or ``grammar-ppo``.
        env_id: a registered primitive-level env.
        steps: the training budget in env steps (primitives).
        seed: seeds the model and the training env; evaluation uses other reset seeds.
        out_dir: where to write.
        grammar: the mask's grammar (``grammar-ppo`` only).
        eval_every: env steps between evaluations.
        eval_episodes: episodes per evaluation.
        language: the task's valid sequences, for the evaluation's coverage columns.
        progress_bar: show a tqdm progress bar over env steps.
        tensorboard: write SB3's TensorBoard logs (the tensorboard package is a dependency).
        env_kwargs: passed to ``gym.make``.
        ppo_kwargs: overrides of ``ppo_defaults`` (``n_steps`` per env).
        n_envs: training envs (see the module docstring).
        vec_env: the ``VecEnv`` backend for ``n_envs > 1`` (``grouped``, ``subproc``, ``dummy``).
        stop_on_success: end training at the first evaluation after the one at 0 steps
            with success >= 0.9 (the budget is then an upper bound; ``env_steps`` says what
            was spent).
        ppo_defaults: the task's PPO settings over :data:`agents.gating.DEFAULT_PPO_KWARGS`
            (``mpgrammar train`` gives the task's tuned ones), fitted to ``steps``
            (``agents.ppo_settings``); None: the defaults.
    """
    configure_torch()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    counter = training_vec_env(kind, env_id, grammar, n_envs, vec_env, env_kwargs)
    settings = training_ppo_kwargs(n_envs, steps, ppo_kwargs, ppo_defaults)
    log_dir = str(out / "tensorboard") if tensorboard else None
    agent = make_gating_agent(kind, counter, seed, grammar, log_dir, settings)
    started = time.perf_counter()
    run = _Run(
        agent=agent,
        eval_env=make_env(env_id, **(env_kwargs or {})),
        counter=counter,
        eval_every=eval_every,
        eval_episodes=eval_episodes,
        eval_seed=EVAL_SEED_OFFSET + 1000 * seed,
        language=language,
        csv_path=out / "learning_curve.csv",
        started=started,
        stop_on_success=stop_on_success,
    )
    callbacks: list[BaseCallback] = [_LearningCurve(run)]
    if progress_bar:
        callbacks.append(_Progress(steps, f"{kind} {env_id}"))
    try:
        agent.model.learn(steps, callback=CallbackList(callbacks))
        if run.last_eval != agent.model.num_timesteps:
            run.evaluate(agent.model.num_timesteps)
    finally:
        counter.close()
    wall_clock = time.perf_counter() - started
    agent.save(out / "agent")
    reached = [r["env_steps"] for r in run.rows if r["success_rate"] >= SUCCESS_THRESHOLD]
    assert run.last is not None
    return TrainingResult(
        agent=agent,
        curve=tuple(run.rows),
        env_steps=counter.env_steps,
        physics_steps=counter.physics_steps,
        wall_clock_s=wall_clock,
        steps_to_threshold=int(reached[0]) if reached else None,
        final=run.last,
    )


def build(request: BuildRequest) -> BuiltAgent:
    """The PPO kinds (``agents.registry``): train for ``request.ppo_steps`` and save.

    ``grammar-ppo`` masks with the grammar induced from the demonstrations, so it counts them;
    plain and feasibility-masked PPO learn from the env alone. The PPO settings are
    ``request.ppo_defaults`` fitted to the budget.
    """
    kind = get_agent_kind(request.kind)
    grammar = None
    if kind.uses_grammar:
        grammar = parse_grammar(request.grammar_text, f"<induced grammar, seed {request.seed}>")
    trained = train_gating(
        request.kind,
        request.env_id,
        request.ppo_steps,
        request.seed,
        request.out_dir,
        grammar=grammar,
        eval_every=request.eval_every,
        eval_episodes=request.curve_episodes,
        language=request.language,
        tensorboard=False,
        env_kwargs=dict(request.env_kwargs),
        ppo_defaults=request.ppo_defaults,
    )
    return BuiltAgent(
        trained.agent,
        demonstrations=len(request.demonstrations) if kind.uses_demonstrations else 0,
        env_steps=trained.env_steps,
        physics_steps=trained.physics_steps,
        wall_clock_s=trained.wall_clock_s,
        curve=trained.curve,
        steps_to_90=trained.steps_to_threshold,
    )
