"""PPO gating policies on the primitive action space: plain, feasibility-masked, grammar-masked.

- ``ppo``: stable-baselines3 PPO with an MLP on the env's observation.
- ``maskable-ppo``: sb3-contrib MaskablePPO with the env's feasibility ``action_masks()``.
- ``grammar-ppo``: MaskablePPO on :class:`agents.grammar_mask.GrammarMaskWrapper`, whose mask is
  feasibility AND the support of the grammar's next-primitive distribution.

:class:`GatingAgent` gives all three the evaluation interface of :mod:`agents.evaluation`
(masks passed to the maskable ones, the grammar wrapper put around the env for the third) and
one save format: a directory with ``model.zip`` (SB3's), ``agent.json`` and, for
``grammar-ppo``, ``grammar.pcfg``. Everything runs on the CPU with few torch threads by default
(the tiny MLPs gain nothing from more on a 2-core machine, and parallel jobs share the cores).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from sb3_contrib import MaskablePPO
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv

from agents.errors import AgentError
from agents.grammar_mask import GrammarMaskWrapper
from agents.registry import agent_names
from agents.saved import read_metadata, write_metadata
from grammar.model import Grammar
from grammar.text import read_grammar, write_grammar

KINDS = agent_names(trainable=True)
"""The PPO variants (the trainable kinds of ``agents.registry``)."""
FORMAT = "mpgrammar.gating_agent"
FORMAT_VERSION = 1
DEFAULT_TORCH_THREADS = 1

# PPO settings for short episodes of expensive steps: small rollouts so that the policy updates
# often within a budget of a few thousand primitives.
DEFAULT_PPO_KWARGS: dict[str, Any] = {
    "n_steps": 128,
    "batch_size": 64,
    "n_epochs": 10,
    "learning_rate": 3e-4,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "ent_coef": 0.01,
}


def configure_torch(threads: int = DEFAULT_TORCH_THREADS) -> None:
    """Limit torch's intra-op threads (call once per process)."""
    torch.set_num_threads(max(1, threads))


def check_kind(kind: str) -> str:
    if kind not in KINDS:
        raise AgentError(f"unknown gating agent {kind!r} (choose from {', '.join(KINDS)})")
    return kind


def wrap_for_kind(env: gym.Env, kind: str, grammar: Grammar | None) -> gym.Env:
    """The env as the agent of ``kind`` sees it (the grammar mask for ``grammar-ppo``)."""
    if check_kind(kind) != "grammar-ppo":
        return env
    if grammar is None:
        raise AgentError("grammar-ppo needs a grammar for its mask")
    return GrammarMaskWrapper(env, grammar)


@dataclass
class GatingAgent:
    """A trained (or training) SB3 model with the evaluation interface.

    Args:
        kind: one of ``KINDS``.
        model: the SB3 PPO or MaskablePPO model.
        grammar: the mask's grammar, for ``grammar-ppo``.
    """

    kind: str
    model: PPO | MaskablePPO
    grammar: Grammar | None = None

    @property
    def uses_masks(self) -> bool:
        return self.kind != "ppo"

    def wrap_env(self, env: gym.Env) -> gym.Env:
        return wrap_for_kind(env, self.kind, self.grammar)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
        action_masks: Any = None,
    ) -> tuple[Any, Any]:
        if isinstance(self.model, MaskablePPO):
            return self.model.predict(
                observation, state, episode_start, deterministic, action_masks=action_masks
            )
        return self.model.predict(observation, state, episode_start, deterministic)

    def save(self, path: str | Path) -> None:
        """Write ``path/model.zip``, ``path/agent.json`` and the grammar if any."""
        directory = Path(path)
        directory.mkdir(parents=True, exist_ok=True)
        self.model.save(directory / "model.zip")
        entries: dict[str, Any] = {}
        if self.grammar is not None:
            write_grammar(self.grammar, directory / "grammar.pcfg")
            entries["grammar"] = "grammar.pcfg"
        write_metadata(directory, FORMAT, FORMAT_VERSION, self.kind, **entries)

    @classmethod
    def load(cls, path: str | Path, device: str = "cpu") -> GatingAgent:
        """Read an agent written by :meth:`save`.

        Raises:
            AgentError: ``path/agent.json`` is missing or not a gating agent.
        """
        directory = Path(path)
        meta = read_metadata(directory, "gating agent", FORMAT, FORMAT_VERSION)
        kind = check_kind(str(meta["agent"]))
        algorithm = PPO if kind == "ppo" else MaskablePPO
        model = algorithm.load(directory / "model.zip", device=device)
        grammar = read_grammar(directory / meta["grammar"]) if "grammar" in meta else None
        return cls(kind, model, grammar)


def make_gating_agent(
    kind: str,
    env: gym.Env | VecEnv,
    seed: int,
    grammar: Grammar | None = None,
    tensorboard_log: str | None = None,
    ppo_kwargs: dict[str, Any] | None = None,
) -> GatingAgent:
    """A fresh PPO / MaskablePPO gating agent on ``env`` (already wrapped for its kind).

    Args:
        kind: one of ``KINDS``.
        env: the training env or VecEnv, wrapped by :func:`wrap_for_kind`.
        seed: seeds SB3 (torch, the action sampling and the env's first reset).
        grammar: the mask's grammar for ``grammar-ppo`` (kept for saving).
        tensorboard_log: a directory for SB3's TensorBoard logs, or None.
        ppo_kwargs: overrides of ``DEFAULT_PPO_KWARGS``.
    """
    check_kind(kind)
    if kind == "grammar-ppo" and grammar is None:
        raise AgentError("grammar-ppo needs a grammar")
    settings = {**DEFAULT_PPO_KWARGS, **(ppo_kwargs or {})}
    algorithm = PPO if kind == "ppo" else MaskablePPO
    model = algorithm(
        "MlpPolicy",
        env,
        seed=seed,
        device="cpu",
        verbose=0,
        tensorboard_log=tensorboard_log,
        **settings,
    )
    return GatingAgent(kind, model, grammar if kind == "grammar-ppo" else None)


def load(path: Path, rng: Any = None) -> GatingAgent:
    """The PPO kinds' loader (``agents.registry``); ``rng`` is unused (SB3 seeds itself)."""
    return GatingAgent.load(path)
