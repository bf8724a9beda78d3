"""Training a gating agent for a budget of env steps, with a learning curve and its costs.

The learning curve is our own evaluation loop (:func:`agents.evaluation.evaluate_agent`, with
masks for the maskable agents: SB3's plain ``EvalCallback`` would ignore them) run every
``eval_every`` env steps on a separate env, appended to ``learning_curve.csv`` as it goes.
"Env steps to 90%" is the env steps of the first evaluation whose success rate is >= 0.9.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from agents.evaluation import PHYSICS_STEPS_KEY, EvaluationResult, evaluate_agent
from agents.gating import GatingAgent, configure_torch, make_gating_agent, wrap_for_kind
from agents.registry import BuildRequest, BuiltAgent, get_agent_kind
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


class CostCounter(gym.Wrapper):
    """Counts env steps and physics steps (``info["physics_steps"]``) through an env."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.env_steps = 0
        self.physics_steps = 0

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        result = self.env.step(action)
        self.env_steps += 1
        self.physics_steps += int(result[4].get(PHYSICS_STEPS_KEY, 0))
        return result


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
        return True


@dataclass
class _Run:
    agent: GatingAgent | None
    eval_env: gym.Env
    counter: CostCounter
    eval_every: int
    eval_episodes: int
    eval_seed: int
    language: Collection[tuple[str, ...]]
    csv_path: Path
    started: float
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
        ppo_kwargs: overrides of :data:`agents.gating.DEFAULT_PPO_KWARGS`.
    """
    configure_torch()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    counter = CostCounter(make_env(env_id, **(env_kwargs or {})))
    train_env = DummyVecEnv([lambda: Monitor(wrap_for_kind(counter, kind, grammar))])
    log_dir = str(out / "tensorboard") if tensorboard else None
    agent = make_gating_agent(kind, train_env, seed, grammar, log_dir, ppo_kwargs)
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
    )
    callbacks: list[BaseCallback] = [_LearningCurve(run)]
    if progress_bar:
        callbacks.append(_Progress(steps, f"{kind} {env_id}"))
    agent.model.learn(steps, callback=CallbackList(callbacks))
    if run.last_eval != agent.model.num_timesteps:
        run.evaluate(agent.model.num_timesteps)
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
    plain and feasibility-masked PPO learn from the env alone.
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
