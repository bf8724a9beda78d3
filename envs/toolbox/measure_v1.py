"""Measurements of ``ToolboxAssembly-v1`` (``mpgrammar bench toolbox-v1`` prints them).

- :func:`demonstrator_episodes`: the scripted demonstrator in random v1 situations, each
  demonstrating a valid assembly chosen at random (no retries).
- :func:`replay_episodes`: the same through the env, a valid assembly replayed step by step with
  the env's (contextual) library.
- :func:`random_episodes`: uniformly random or masked-random primitives until the episode ends.

Each episode reports whether it succeeded, why it ended, whether the physics stayed sane (no
MuJoCo warning, finite state) and the lowest height any item reached (the floor is at -0.75 m:
nothing may fall through it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import gymnasium as gym
import numpy as np

from envs.base import PrimitiveEnv
from envs.demonstrator import ScriptedDemonstrator
from envs.registry import make_scene, register_envs
from envs.scenes import Scene
from envs.toolbox.logic_v1 import choose_assembly
from envs.toolbox.scene import ITEMS

ENV_ID = "MPGrammar/ToolboxAssembly-v1"
TASK = "toolbox-v1"
#: The collision floor's height (``toolbox_v1.xml``): an item below it fell out of the world.
FLOOR_Z_M = -0.75
_ITEMS = tuple(item for items in ITEMS.values() for item in items)


@dataclass(frozen=True, slots=True)
class Episode:
    """One measured episode.

    Attributes:
        success: the assembly completed keeping the rule.
        reason: why it ended (``"assembled"``, ``"wrong_order"``, ``"item_off_table"``,
            ``"sim_error"``, ``"truncated"``, or ``""`` for a demonstration that did not finish).
        sane: no MuJoCo warning and a finite state throughout.
        lowest_item_z_m: the lowest height of any item's frame after any primitive.
        primitives: primitives executed.
    """

    success: bool
    reason: str
    sane: bool
    lowest_item_z_m: float
    primitives: int

    @property
    def in_world(self) -> bool:
        """No item fell through the floor."""
        return self.lowest_item_z_m > FLOOR_Z_M - 0.01


def _lowest_item_z(scene: Scene) -> float:
    model, data = scene.model, scene.data
    return float(min(data.xpos[model.body(item).id, 2] for item in _ITEMS))


def demonstrator_episodes(n_episodes: int, seed: int = 0) -> list[Episode]:
    """The scripted demonstrator in ``n_episodes`` random situations (episode ``e`` draws its
    situation, its assembly and the demonstrator's noise from ``default_rng((seed, e))``)."""
    scene = make_scene(TASK)
    episodes = []
    for e in range(n_episodes):
        rng = np.random.default_rng((seed, e))
        scene.reset(rng)
        sequence = choose_assembly(scene, rng)
        demonstrator = ScriptedDemonstrator(scene, rng)
        lowest = _lowest_item_z(scene)
        for name in sequence:
            demonstrator.demonstrate(name)
            lowest = min(lowest, _lowest_item_z(scene))
        data = scene.data
        sane = sum(w.number for w in data.warning) == 0 and bool(
            np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
        )
        success = bool(scene.is_success()) and sane
        episodes.append(
            Episode(success, "assembled" if success else "", sane, lowest, len(sequence))
        )
    return episodes


def _env(library_path: str | None) -> PrimitiveEnv:
    register_envs()
    env = gym.make(ENV_ID, library_path=library_path)
    return cast(PrimitiveEnv, env.unwrapped)


#: ``(step, info) -> action``, or None to stop the episode there.
Chooser = Callable[[int, dict[str, Any]], int | None]


def _run(env: PrimitiveEnv, seed: int, choose: Chooser) -> Episode:
    """One episode from ``reset(seed)``; ``choose(step, info) -> action`` picks the actions."""
    obs, info = env.reset(seed=seed)
    lowest, sane, n = _lowest_item_z(env.scene), True, 0
    while True:
        action = choose(n, info)
        if action is None:
            return Episode(False, "", sane, lowest, n)
        obs, _, terminated, truncated, info = env.step(action)
        n += 1
        lowest = min(lowest, _lowest_item_z(env.scene))
        sane = sane and "sim_error" not in info and bool(np.isfinite(obs).all())
        if terminated or truncated:
            reason = info["reason"] or ("truncated" if truncated else "")
            return Episode(bool(info["is_success"]), reason, sane, lowest, n)


def replay_episodes(
    n_episodes: int, seed: int = 0, library_path: str | None = None
) -> list[Episode]:
    """A valid assembly, chosen at random, replayed through the env in ``n_episodes`` random
    situations (episode ``e``: ``reset(seed=seed * 100_000 + e)``, the assembly from
    ``default_rng((seed, e))``), with the shipped contextual library or ``library_path``."""
    env = _env(library_path)
    names = env.primitive_names
    episodes = []
    for e in range(n_episodes):
        sequence = choose_assembly(env.scene, np.random.default_rng((seed, e)))
        actions = [names.index(name) for name in sequence]

        def choose(step: int, info: dict[str, Any], actions: list[int] = actions) -> int | None:
            return actions[step] if step < len(actions) else None

        episodes.append(_run(env, seed * 100_000 + e, choose))
    return episodes


def random_episodes(n_episodes: int, masked: bool, seed: int = 0) -> list[Episode]:
    """Uniformly random primitives (among the feasible ones if ``masked``) until the episode
    ends (terminated, or truncated after ``max_primitives``)."""
    env = _env(None)
    episodes = []
    for e in range(n_episodes):
        rng = np.random.default_rng((seed, e, masked))

        def choose(step: int, info: dict[str, Any], rng: np.random.Generator = rng) -> int:
            if masked:
                return int(rng.choice(np.flatnonzero(info["action_mask"])))
            return int(rng.integers(env.action_space.n))

        episodes.append(_run(env, seed * 100_000 + e, choose))
    return episodes
