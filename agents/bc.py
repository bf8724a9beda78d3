"""The ``bc`` baseline: behaviour cloning, observation -> primitive, masked at execution.

Library. The issue asks for a well-kept library such as ``imitation``'s BC on an SB3 policy.
``imitation`` (1.0.1, the latest on PyPI) does not install with this project: it requires
``gymnasium~=0.29`` and ``stable-baselines3~=2.2.1``, and this project runs Gymnasium 1.x and
SB3 2.9 (pip: "Cannot install gymnasium==1.4.0 and imitation==1.0.1 because these package
versions have conflicting dependencies"). So the policy is SB3's own ``ActorCriticPolicy`` (the
MLP PPO trains, so a BC policy has PPO's architecture), trained by the plain supervised loop
that ``imitation.algorithms.bc`` runs: minimise ``-log pi(a|o) - ent_weight * entropy +
l2_weight * ||theta||^2 / 2`` over minibatches with the policy's Adam optimiser (imitation's
defaults: ``ent_weight=1e-3``, ``l2_weight=0``, batch size 32). The value head is not trained.

The (observation, primitive) pairs. The demonstrations are primitive-name sequences; the
observations are obtained by executing each demonstrated sequence open loop in the env from a
reset (demonstration ``i`` from ``reset(seed=seed + i)``) and recording the observation before
each primitive, until the sequence is done or the episode ends (the toolbox ends when the
eighth item is handed over, before the last ``home``; the primitives after an episode's end
have no observation and are dropped). These are the env's observations of the demonstrated
decisions, not those of the recorded demonstration scenes (which log robot states only); their
env steps and physics steps are the agent's cost (``collection``). Observations are
standardised by the pairs' mean and standard deviation (entries that do not vary keep scale 1).

Execution. The logits of infeasible primitives are set to ``-inf`` (when ``uses_masks``);
``deterministic`` takes the most probable feasible primitive, otherwise one is sampled with the
agent's ``numpy`` generator. An all-False mask is ignored. ``predict`` returns, as every agent
does, one :class:`agents.sequence_policy.SequenceState` per env with the episode's history
(BC's choice depends on the observation only).

Its language is not a property of the policy alone (it depends on the observations the env
returns): sample it by rolling the agent out (:func:`agents.language.rollout_language`).

Save format: a directory with ``policy.pt`` (the policy's ``state_dict``, ``torch.save``;
loaded with ``torch.load(weights_only=True)``, which runs no code) and ``agent.json`` (primitive
names, network, observation standardisation, collection costs).
"""

from __future__ import annotations

import io
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.policies import ActorCriticPolicy

from agents.demonstration_policy import demonstration_indices
from agents.errors import AgentError
from agents.evaluation import PHYSICS_STEPS_KEY
from agents.gating import configure_torch
from agents.registry import BuildRequest, BuiltAgent
from agents.saved import member_path, read_metadata, write_atomically, write_metadata
from agents.sequence_policy import SequenceState, batch_masks, batch_starts, fallback_mask
from agents.weights import read_state_dict

FORMAT = "mpgrammar.bc_agent"
FORMAT_VERSION = 1
DEFAULT_NET_ARCH = (64, 64)


@dataclass(frozen=True, slots=True)
class DemonstrationPairs:
    """The (observation, primitive) pairs of the demonstrations and what collecting them cost.

    Attributes:
        observations: ``(n_pairs, obs_dim)`` the observation before each primitive.
        actions: ``(n_pairs,)`` the primitive (action index) demonstrated there.
        env_steps: primitives executed to collect them.
        physics_steps: the physics steps of those primitives (``info["physics_steps"]``).
    """

    observations: NDArray[np.float32]
    actions: NDArray[np.int64]
    env_steps: int
    physics_steps: int


@dataclass(frozen=True, slots=True)
class BCSettings:
    """The supervised loop's settings (imitation's BC defaults where it has them).

    Attributes:
        epochs: passes over the pairs.
        batch_size: pairs per gradient step.
        learning_rate: Adam's step size.
        ent_weight: weight of the entropy bonus.
        l2_weight: weight of the L2 penalty on the parameters.
        net_arch: hidden layer sizes of the policy and value networks.
    """

    epochs: int = 200
    batch_size: int = 32
    learning_rate: float = 1e-3
    ent_weight: float = 1e-3
    l2_weight: float = 0.0
    net_arch: tuple[int, ...] = DEFAULT_NET_ARCH


def demonstration_pairs(
    demonstrations: Sequence[Sequence[str]], env: gym.Env, seed: int
) -> DemonstrationPairs:
    """Execute each demonstration in ``env`` and record the observation before each primitive.

    Demonstration ``i`` starts from ``env.reset(seed=seed + i)``; a sequence stops early when the
    episode ends (see the module docstring).

    Raises:
        AgentError: no demonstrations, an empty one, or a primitive the env does not have.
    """
    names = env.unwrapped.primitive_names  # type: ignore[attr-defined]
    observations: list[NDArray[np.float32]] = []
    actions: list[int] = []
    env_steps = physics_steps = 0
    for i, demo in enumerate(demonstration_indices(demonstrations, names)):
        obs, _ = env.reset(seed=seed + i)
        for action in demo:
            observations.append(np.asarray(obs, dtype=np.float32).reshape(-1))
            actions.append(action)
            obs, _, terminated, truncated, info = env.step(action)
            env_steps += 1
            physics_steps += int(info.get(PHYSICS_STEPS_KEY, 0))
            if terminated or truncated:
                break
    return DemonstrationPairs(
        np.stack(observations), np.asarray(actions, dtype=np.int64), env_steps, physics_steps
    )


def _make_policy(obs_dim: int, n_actions: int, net_arch: Sequence[int]) -> ActorCriticPolicy:
    return ActorCriticPolicy(
        spaces.Box(-np.inf, np.inf, (obs_dim,), dtype=np.float32),
        spaces.Discrete(n_actions),
        lambda _: 0.0,  # the optimiser's rate is set by train_bc
        net_arch=list(net_arch),
    )


def standardisation(observations: NDArray[np.float32]) -> tuple[NDArray[np.float32], ...]:
    """``(mean, scale)`` per observation entry; scale 1 where the entry does not vary."""
    mean = observations.mean(axis=0)
    std = observations.std(axis=0)
    return mean.astype(np.float32), np.where(std > 1e-6, std, 1.0).astype(np.float32)


def train_bc(
    pairs: DemonstrationPairs, n_actions: int, seed: int, settings: BCSettings | None = None
) -> tuple[ActorCriticPolicy, NDArray[np.float32], NDArray[np.float32]]:
    """Fit an SB3 ``ActorCriticPolicy`` to the pairs by imitation's BC loss.

    Torch's global generator is forked for the run (seeded with ``seed``) and restored after,
    so the result depends on ``seed`` only and nothing else's randomness changes. Torch is
    limited to one thread (:func:`agents.gating.configure_torch`, as for PPO): with two on a
    shared 2-core machine these tiny steps ran 16x slower, measured.

    Returns:
        ``(policy, obs_mean, obs_scale)``: the policy takes standardised observations.
    """
    settings = settings or BCSettings()
    configure_torch()
    mean, scale = standardisation(pairs.observations)
    obs = torch.as_tensor((pairs.observations - mean) / scale)
    actions = torch.as_tensor(pairs.actions)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        policy = _make_policy(obs.shape[1], n_actions, settings.net_arch)
        optimizer = torch.optim.Adam(policy.parameters(), lr=settings.learning_rate)
        generator = torch.Generator().manual_seed(seed)
        policy.train()
        for _ in range(settings.epochs):
            order = torch.randperm(len(actions), generator=generator)
            for start in range(0, len(actions), settings.batch_size):
                batch = order[start : start + settings.batch_size]
                _, log_prob, entropy = policy.evaluate_actions(obs[batch], actions[batch])
                assert entropy is not None
                l2 = sum(torch.sum(p**2) for p in policy.parameters())
                loss = (
                    -log_prob.mean()
                    - settings.ent_weight * entropy.mean()
                    + settings.l2_weight * l2 / 2
                )
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
    policy.eval()
    return policy, mean, scale


class BCAgent:
    """A behaviour-cloned policy over an env's primitives; SB3-like ``predict``.

    Args:
        policy: the SB3 policy, taking standardised observations.
        primitive_names: the env's primitives in action-index order.
        obs_mean, obs_scale: ``(obs_dim,)`` the standardisation of observations.
        use_masks: restrict choices to the ``action_masks`` passed to :meth:`predict`.
        rng: the source of randomness for sampling; a fresh unseeded one if None.
        net_arch: the policy's hidden layers (saved, to rebuild it on loading).
        collection: what collecting the training pairs cost (``pairs``, ``env_steps``,
            ``physics_steps``), saved with the agent.

    Construction limits torch to one thread (:func:`agents.gating.configure_torch`).
    """

    kind = "bc"

    def __init__(
        self,
        policy: ActorCriticPolicy,
        primitive_names: Sequence[str],
        obs_mean: NDArray[np.float32],
        obs_scale: NDArray[np.float32],
        use_masks: bool = True,
        rng: np.random.Generator | None = None,
        net_arch: Sequence[int] = DEFAULT_NET_ARCH,
        collection: dict[str, int] | None = None,
    ) -> None:
        configure_torch()
        self.policy = policy
        self.primitive_names = tuple(primitive_names)
        self.obs_mean = np.asarray(obs_mean, dtype=np.float32)
        self.obs_scale = np.asarray(obs_scale, dtype=np.float32)
        self.use_masks = self.uses_masks = use_masks
        self.rng = rng if rng is not None else np.random.default_rng()
        self.net_arch = tuple(int(n) for n in net_arch)
        self.collection = dict(collection or {})

    def action_probabilities(
        self, observations: Any, action_masks: NDArray[np.bool_] | None = None
    ) -> NDArray[np.float64]:
        """``(n_envs, n_actions)`` the policy's choice distribution, masked logits at -inf."""
        obs = np.asarray(observations, dtype=np.float32).reshape(-1, self.obs_mean.shape[0])
        with torch.no_grad():
            tensor = torch.as_tensor((obs - self.obs_mean) / self.obs_scale)
            distribution = self.policy.get_distribution(tensor)
            assert isinstance(distribution, CategoricalDistribution)
            logits = distribution.distribution.logits.double()
        if action_masks is not None:
            masks = np.stack([fallback_mask(m, logits.shape[1]) for m in action_masks])
            logits = logits.masked_fill(~torch.as_tensor(masks), -torch.inf)
        return torch.softmax(logits, dim=1).numpy()

    def predict(
        self,
        observation: Any,
        state: Sequence[SequenceState] | None = None,
        episode_start: Any = None,
        deterministic: bool = False,
        action_masks: Any = None,
    ) -> tuple[NDArray[np.int64], tuple[SequenceState, ...]]:
        """The next primitive for each env: the contract of
        :meth:`agents.sequence_policy.SequencePolicy.predict` (``observation`` ``(obs_dim,)``
        or ``(n_envs, obs_dim)``, per-env states with the history, ``episode_start`` resetting
        them, masks when ``uses_masks``), choosing from the observation."""
        batched, n_envs, starts = batch_starts(observation, episode_start)
        states = list(state) if state is not None else [SequenceState()] * n_envs
        if len(states) != n_envs:
            raise AgentError(f"state holds {len(states)} envs, the observation {n_envs}")
        masks = batch_masks(action_masks, n_envs) if self.uses_masks else None
        probs = self.action_probabilities(observation, masks)
        if deterministic:
            actions = np.argmax(probs, axis=1).astype(np.int64)
        else:
            actions = np.array([self.rng.choice(len(p), p=p / p.sum()) for p in probs])
        new_states = tuple(
            replace(
                SequenceState() if starts[i] else states[i],
                history=(() if starts[i] else states[i].history) + (int(actions[i]),),
            )
            for i in range(n_envs)
        )
        return (actions if batched else actions.reshape(())), new_states

    # -- persistence --------------------------------------------------------------------------

    def save(self, path: str | Path) -> None:
        """Write ``path/policy.pt`` and ``path/agent.json`` (the directory is created)."""
        directory = Path(path)
        directory.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        torch.save(self.policy.state_dict(), buffer)
        write_atomically(directory / "policy.pt", buffer.getvalue())
        write_metadata(
            directory,
            FORMAT,
            FORMAT_VERSION,
            self.kind,
            weights="policy.pt",
            primitive_names=list(self.primitive_names),
            use_masks=self.use_masks,
            net_arch=list(self.net_arch),
            obs_mean=self.obs_mean.tolist(),
            obs_scale=self.obs_scale.tolist(),
            collection=self.collection,
        )

    @classmethod
    def load(cls, path: str | Path, rng: np.random.Generator | None = None) -> BCAgent:
        """Read an agent written by :meth:`save` (``torch.load(weights_only=True)``).

        Raises:
            AgentError: ``path/agent.json`` missing or of another kind, the weights missing,
                too large, or not those of the described network.
        """
        directory = Path(path)
        meta = read_metadata(directory, "BC agent", FORMAT, FORMAT_VERSION)
        weights = member_path(meta, "weights", directory)
        mean = np.asarray(meta["obs_mean"], dtype=np.float32)
        names = meta["primitive_names"]
        policy = _make_policy(mean.shape[0], len(names), meta["net_arch"])
        state_dict = read_state_dict(weights)
        try:
            policy.load_state_dict(state_dict)
        except (RuntimeError, ValueError) as error:
            raise AgentError(f"{weights}: not the weights of the BC policy ({error})") from None
        policy.eval()
        return cls(
            policy,
            names,
            mean,
            np.asarray(meta["obs_scale"], dtype=np.float32),
            use_masks=bool(meta["use_masks"]),
            rng=rng,
            net_arch=meta["net_arch"],
            collection=dict(meta["collection"]),
        )


def build_bc(
    demonstrations: Sequence[Sequence[str]],
    env: gym.Env,
    seed: int,
    settings: BCSettings | None = None,
    use_masks: bool = True,
) -> BCAgent:
    """Collect the demonstrations' pairs in ``env`` (:func:`demonstration_pairs`) and clone them.

    Args:
        demonstrations: primitive-name sequences.
        env: the env to collect the observations in (and that the agent will act in).
        seed: the reset seeds of the collection (``seed + i``), the training and the sampling.
        settings: the supervised loop's settings.
        use_masks: mask infeasible primitives at execution.
    """
    settings = settings or BCSettings()
    pairs = demonstration_pairs(demonstrations, env, seed)
    names = env.unwrapped.primitive_names  # type: ignore[attr-defined]
    policy, mean, scale = train_bc(pairs, len(names), seed, settings)
    collection = {
        "pairs": len(pairs.actions),
        "env_steps": pairs.env_steps,
        "physics_steps": pairs.physics_steps,
    }
    return BCAgent(
        policy,
        names,
        mean,
        scale,
        use_masks=use_masks,
        rng=np.random.default_rng(seed),
        net_arch=settings.net_arch,
        collection=collection,
    )


def build(request: BuildRequest) -> BuiltAgent:
    """The ``bc`` kind's ``build`` (``agents.registry``): :func:`build_bc` in
    ``request.env_id``, saved in ``request.out_dir/agent``. Its cost: the demonstrations, and the
    env and physics steps of executing them to collect the observations."""
    from envs.registry import make_env

    started = time.perf_counter()
    env = make_env(request.env_id, **dict(request.env_kwargs))
    try:
        agent = build_bc(request.demonstrations, env, request.seed)
    finally:
        env.close()
    agent.save(request.out_dir / "agent")
    return BuiltAgent(
        agent,
        demonstrations=len(request.demonstrations),
        env_steps=agent.collection["env_steps"],
        physics_steps=agent.collection["physics_steps"],
        wall_clock_s=time.perf_counter() - started,
    )


def load(path: Path, rng: np.random.Generator | None = None) -> BCAgent:
    """The ``bc`` kind's loader (``agents.registry``)."""
    return BCAgent.load(path, rng)
