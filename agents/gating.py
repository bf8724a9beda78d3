"""PPO gating policies on the primitive action space: plain, feasibility-masked, grammar-masked.

- ``ppo``: stable-baselines3 PPO with an MLP on the env's observation.
- ``maskable-ppo``: sb3-contrib MaskablePPO with the env's feasibility ``action_masks()``.
- ``grammar-ppo``: MaskablePPO on :class:`agents.grammar_mask.GrammarMaskWrapper`, whose mask is
  feasibility AND the support of the grammar's next-primitive distribution.

:class:`GatingAgent` gives all three the evaluation interface of :mod:`agents.evaluation`
(masks passed to the maskable ones, the grammar wrapper put around the env for the third) and
one save format. Everything runs on the CPU with few torch threads by default (the tiny MLPs
gain nothing from more on a 2-core machine, and parallel jobs share the cores).

Save format (version 2), a directory:

- ``agent.json`` (``agents.saved``): the kind, the algorithm (``PPO`` or ``MaskablePPO``), the
  policy's keyword arguments and the observation and action spaces in plain JSON, the PPO
  settings, and the names of the files below;
- ``policy.pt``: the policy's weights, a ``torch.save`` of its ``state_dict``, read back with
  ``torch.load(weights_only=True)``, which unpickles tensors and plain containers only;
- ``grammar.pcfg`` for ``grammar-ppo``;
- ``model.zip``: SB3's own file, for SB3's tools. SB3's loader unpickles entries of it (a
  crafted file runs code), so :meth:`GatingAgent.load` never reads it unless asked to with
  ``trust_pickle=True`` (``mpgrammar evaluate --trust-pickle``); a version-1 directory, which
  holds nothing else, is refused without it.

Loading rebuilds the model from the JSON (the algorithm with a placeholder env of the saved
spaces) and puts the weights in; the optimiser's state is not kept, so a loaded agent predicts
exactly as the saved one but does not resume training where it stopped.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from sb3_contrib import MaskablePPO
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from agents.errors import AgentError
from agents.grammar_mask import GrammarMaskWrapper
from agents.registry import agent_names
from agents.saved import entry, member_path, read_metadata, write_metadata
from agents.spaces import describe_space, space_from_json, space_to_json
from agents.weights import read_state_dict
from grammar.model import Grammar
from grammar.text import read_grammar, write_grammar
from mpgrammar.files import atomic_write

KINDS = agent_names(trainable=True)
"""The PPO variants (the trainable kinds of ``agents.registry``)."""
FORMAT = "mpgrammar.gating_agent"
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
POLICY_FILE = "policy.pt"
SB3_FILE = "model.zip"
GRAMMAR_FILE = "grammar.pcfg"
DEFAULT_TORCH_THREADS = 1
ALGORITHMS: dict[str, type[PPO] | type[MaskablePPO]] = {"PPO": PPO, "MaskablePPO": MaskablePPO}
ACTIVATIONS = ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")
"""The ``torch.nn`` activations a saved ``policy_kwargs["activation_fn"]`` may name."""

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

    def check_env(self, env: gym.Env, env_id: str) -> None:
        """Check that the agent was trained for ``env``: its spaces (the grammar mask of
        ``grammar-ppo`` changes neither), then, for ``grammar-ppo``, the grammar's primitives.

        Raises:
            AgentError: the observation or action space differs (an agent of another task), or
                the grammar names a primitive the env lacks.
        """
        for name, mine, theirs in (
            ("observation", self.model.observation_space, env.observation_space),
            ("action", self.model.action_space, env.action_space),
        ):
            if mine != theirs:
                raise AgentError(
                    f"this {self.kind} agent was trained on another env: its {name} space is "
                    f"{describe_space(mine)}, {env_id}'s is {describe_space(theirs)}"
                )
        self.wrap_env(env)

    def save(self, path: str | Path) -> None:
        """Write ``agent.json``, ``policy.pt``, SB3's ``model.zip`` and the grammar if any.

        Raises:
            AgentError: a file cannot be written (named), or the policy's keyword arguments
                cannot be written as JSON.
        """
        directory = Path(path)
        directory.mkdir(parents=True, exist_ok=True)
        model = self.model
        entries: dict[str, Any] = {
            "algorithm": type(model).__name__,
            "policy": POLICY_FILE,
            "policy_kwargs": _policy_kwargs_to_json(model.policy_kwargs),
            "observation_space": space_to_json(model.observation_space),
            "action_space": space_to_json(model.action_space),
            "ppo": _ppo_settings(model),
            "sb3_model": SB3_FILE,
        }
        weights = directory / POLICY_FILE
        with atomic_write(weights, AgentError, "policy weights", binary=True) as out:
            torch.save(model.policy.state_dict(), out)
        with atomic_write(directory / SB3_FILE, AgentError, "SB3 model", binary=True) as out:
            model.save(out)  # type: ignore[arg-type]  # a binary file, as SB3 accepts
        if self.grammar is not None:
            write_grammar(self.grammar, directory / GRAMMAR_FILE)
            entries["grammar"] = GRAMMAR_FILE
        write_metadata(directory, FORMAT, FORMAT_VERSION, self.kind, **entries)

    @classmethod
    def load(cls, path: str | Path, device: str = "cpu", trust_pickle: bool = False) -> GatingAgent:
        """Read an agent written by :meth:`save`, unpickling nothing (see the module docstring).

        Args:
            path: the agent's directory.
            device: torch device of the model.
            trust_pickle: read SB3's ``model.zip`` with SB3's own loader instead, which runs
                whatever the file's pickled entries say: only for files of trusted origin.

        Raises:
            AgentError: naming the file at fault: ``agent.json`` missing, malformed or of another
                format; a file it names outside the directory; weights that are not plain
                tensors or do not fit the policy; a version-1 directory without
                ``trust_pickle``.
        """
        directory = Path(path)
        meta = read_metadata(directory, "gating agent", FORMAT, READABLE_VERSIONS)
        kind = check_kind(entry(meta, "agent", str, directory))
        algorithm = PPO if kind == "ppo" else MaskablePPO
        if trust_pickle:
            model = _load_sb3(algorithm, _sb3_path(meta, directory), device)
        elif meta["version"] == 1:
            raise AgentError(
                f"{directory}: an agent saved by an older mpgrammar, as SB3's {SB3_FILE} alone, "
                "which SB3 loads by unpickling entries of the file (a crafted file runs code); "
                "train it again, or pass --trust-pickle if you trust its origin"
            )
        else:
            model = _rebuild(algorithm, meta, directory, device)
        grammar = None
        if "grammar" in meta:
            grammar = read_grammar(member_path(meta, "grammar", directory))
        elif kind == "grammar-ppo":
            raise AgentError(f"{directory / 'agent.json'}: a grammar-ppo agent names no grammar")
        return cls(kind, model, grammar)


class _PlaceholderEnv(gym.Env):
    """Carries a loaded model's spaces; a loaded agent is given its real env to act in."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, **kwargs: Any) -> Any:
        raise AgentError("a loaded agent's placeholder env cannot be reset: give it an env")

    def step(self, action: Any) -> Any:
        raise AgentError("a loaded agent's placeholder env cannot be stepped: give it an env")


def _rebuild(
    algorithm: type[PPO] | type[MaskablePPO], meta: dict[str, Any], directory: Path, device: str
) -> PPO | MaskablePPO:
    """The model described by ``agent.json`` with the weights of ``policy.pt``."""
    where = directory / "agent.json"
    name = entry(meta, "algorithm", str, directory)
    if ALGORITHMS.get(name) is not algorithm:
        raise AgentError(f"{where}: algorithm {name!r} is not the one of a {meta['agent']} agent")
    observation_space = space_from_json(entry(meta, "observation_space", dict, directory), where)
    action_space = space_from_json(entry(meta, "action_space", dict, directory), where)
    policy_kwargs = _policy_kwargs_from_json(entry(meta, "policy_kwargs", dict, directory), where)
    settings = _ppo_settings_from_json(entry(meta, "ppo", dict, directory), where)
    env = DummyVecEnv([lambda: _PlaceholderEnv(observation_space, action_space)])
    try:
        model = algorithm(
            "MlpPolicy", env, device=device, verbose=0, policy_kwargs=policy_kwargs, **settings
        )
    except (ValueError, TypeError, AssertionError) as error:
        raise AgentError(f"{where}: cannot rebuild the {name} model ({error})") from None
    weights = member_path(meta, "policy", directory)
    state = read_state_dict(weights)
    try:
        model.policy.load_state_dict(state, strict=True)
    except (RuntimeError, KeyError, TypeError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise AgentError(f"{weights}: the weights do not fit the saved policy ({first})") from None
    return model


def _sb3_path(meta: dict[str, Any], directory: Path) -> Path:
    path = member_path(meta, "sb3_model", directory) if "sb3_model" in meta else None
    return path if path is not None else directory / SB3_FILE


def _load_sb3(
    algorithm: type[PPO] | type[MaskablePPO], path: Path, device: str
) -> PPO | MaskablePPO:
    """SB3's own loader (it unpickles; only with ``trust_pickle``), its failures as errors."""
    if not path.is_file():  # SB3 would append ".zip" and report "model.zip.zip"
        raise AgentError(f"{path}: no such SB3 model file")
    try:
        return algorithm.load(path, device=device)
    except Exception as error:  # a corrupt or foreign file: SB3 raises many kinds
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise AgentError(
            f"{path}: not a readable SB3 {algorithm.__name__} file ({first[:160]})"
        ) from None


def _policy_kwargs_to_json(policy_kwargs: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in policy_kwargs.items():
        if key == "activation_fn" and isinstance(value, type) and value.__name__ in ACTIVATIONS:
            out[key] = value.__name__
        elif key in ("net_arch", "ortho_init", "log_std_init", "share_features_extractor"):
            out[key] = value
        else:
            raise AgentError(f"policy_kwargs[{key!r}] cannot be saved as JSON (no pickle)")
    return out


def _policy_kwargs_from_json(data: dict[str, Any], where: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key == "activation_fn" and value in ACTIVATIONS:
            out[key] = getattr(torch.nn, value)
        elif (key == "net_arch" and _is_net_arch(value)) or (
            key in ("ortho_init", "share_features_extractor") and isinstance(value, bool)
        ):
            out[key] = value
        elif key == "log_std_init" and _is_number(value):
            out[key] = float(value)
        else:
            raise AgentError(f"{where}: policy_kwargs entry {key!r}: unsupported value {value!r}")
    return out


def _is_net_arch(value: Any) -> bool:
    def layers(items: Any) -> bool:
        return isinstance(items, list) and all(
            isinstance(n, int) and not isinstance(n, bool) and 0 < n <= 65536 for n in items
        )

    if isinstance(value, dict):
        return set(value) <= {"pi", "vf"} and all(layers(v) for v in value.values())
    return layers(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


_PPO_INTEGERS = ("n_steps", "batch_size", "n_epochs")
_PPO_NUMBERS = ("learning_rate", "gamma", "gae_lambda", "ent_coef")


def _ppo_settings(model: PPO | MaskablePPO) -> dict[str, Any]:
    settings = {key: getattr(model, key) for key in _PPO_INTEGERS + _PPO_NUMBERS}
    if not _is_number(settings["learning_rate"]):  # a schedule: its value at the start
        settings["learning_rate"] = float(model.lr_schedule(1.0))
    return settings


def _ppo_settings_from_json(data: dict[str, Any], where: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key in _PPO_INTEGERS and isinstance(value, int) and not isinstance(value, bool):
            if value < 1:
                raise AgentError(f"{where}: ppo entry {key!r} must be positive, got {value}")
            out[key] = value
        elif key in _PPO_NUMBERS and _is_number(value):
            out[key] = float(value)
        else:
            raise AgentError(f"{where}: ppo entry {key!r}: unsupported value {value!r}")
    return out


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


def make_primitive_env(env_id: str, **kwargs: Any) -> gym.Env:
    """``gym.make(env_id)`` of a primitive-level env: discrete primitives with their names.

    Raises:
        EnvError: no such env.
        AgentError: an env without ``primitive_names`` and a discrete action space (such as
            ``CartPole-v1``), which no agent here can act in.
    """
    from envs.registry import make_env, tasks

    env = make_env(env_id, **kwargs)
    names = getattr(env.unwrapped, "primitive_names", None)
    if not isinstance(env.action_space, gym.spaces.Discrete) or names is None:
        env.close()
        raise AgentError(
            f"env {env_id!r} is not a primitive-level env (no discrete primitives with names); "
            f"the tasks' envs: {', '.join(spec.env_id for spec in tasks().values())}"
        )
    return env
