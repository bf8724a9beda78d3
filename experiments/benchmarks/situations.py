"""Success over random situations, for a task whose reset draws the situation (a ``-v1`` task).

In one run, for each task with a ``demonstration_chooser`` (or the one given):

* **scripted demonstrator**: episode ``e`` of seed ``s`` resets the task's scene with
  ``default_rng((s, e))``, the chooser picks a sequence valid in that situation, and the scripted
  IK demonstrator executes it in physics (first attempt only: ``mpgrammar demos`` redoes a
  failed demonstration, this counts it); success is the scene's ``is_success`` with no MuJoCo
  warning;
* **contextual replay**: the env (``gym.make``, its shipped contextual library) is reset with
  seed ``1_000_000 * s + e``, the chooser picks a valid sequence in that situation from
  ``default_rng((s, e))``, and it is stepped primitive by primitive; success is the env's
  ``info["is_success"]`` (the task's rule, read from the physical state).

Each rate is printed with its 95% Wilson interval, the seeds, and the failures by reason. Run:
``python -m experiments.benchmarks.situations [--task T] [--episodes N] [--seeds S ...]`` or
``mpgrammar bench situations``.
"""

from __future__ import annotations

import argparse
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import gymnasium as gym
import numpy as np

from agents.evaluation import wilson_interval
from envs.base import PrimitiveEnv
from envs.demonstrator import ScriptedDemonstrator
from envs.registry import get_task, load_entry_point, make_scene, register_envs, tasks


@dataclass
class Rate:
    """Successes of ``episodes`` episodes, and the failures by reason."""

    successes: int = 0
    episodes: int = 0
    failures: Counter[str] = field(default_factory=Counter)

    def add(self, success: bool, reason: str) -> None:
        self.episodes += 1
        self.successes += success
        if not success:
            self.failures[reason or "not_finished"] += 1

    def __str__(self) -> str:
        low, high = wilson_interval(self.successes, self.episodes)
        rate = self.successes / max(self.episodes, 1)
        failures = ", ".join(f"{k} {v}" for k, v in self.failures.most_common()) or "none"
        return (
            f"{self.successes}/{self.episodes} = {rate:.1%} "
            f"(95% Wilson {low:.1%}-{high:.1%}); failures: {failures}"
        )


def demonstrator_success(task: str, episodes: int, seeds: Sequence[int]) -> Rate:
    """The scripted demonstrator's first attempts in random situations (module docstring)."""
    chooser = load_entry_point(get_task(task).demonstration_chooser)
    scene = make_scene(task)
    rate = Rate()
    for seed in seeds:
        for episode in range(episodes):
            rng = np.random.default_rng((seed, episode))
            scene.reset(rng)
            sequence = chooser(scene, rng)
            demonstrator = ScriptedDemonstrator(scene, rng)
            for name in sequence:
                demonstrator.demonstrate(name)
            warned = sum(w.number for w in scene.data.warning) > 0
            reason = "mujoco_warning" if warned else "scene_not_successful"
            rate.add(bool(scene.is_success()) and not warned, reason)
    return rate


def replay_success(
    task: str, episodes: int, seeds: Sequence[int], library_path: str | None = None
) -> Rate:
    """Valid sequences replayed through the env's (contextual) library (module docstring)."""
    spec = get_task(task)
    chooser = load_entry_point(spec.demonstration_chooser)
    register_envs([spec])
    env = gym.make(spec.env_id, library_path=library_path)
    base = cast(PrimitiveEnv, env.unwrapped)
    rate = Rate()
    for seed in seeds:
        for episode in range(episodes):
            env.reset(seed=1_000_000 * seed + episode)
            sequence = chooser(base.scene, np.random.default_rng((seed, episode)))
            info: dict[str, Any] = {}
            for name in sequence:
                _, _, terminated, truncated, info = env.step(base.primitive_names.index(name))
                if terminated or truncated:
                    break
            rate.add(bool(info.get("is_success")), str(info.get("reason", "")))
    env.close()
    return rate


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default=None, help="a task (default: every -v1-style task)")
    parser.add_argument("--episodes", type=int, default=50, help="episodes per seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--skip-demonstrator", action="store_true")
    args = parser.parse_args(argv)
    names = [args.task] if args.task else [n for n, s in tasks().items() if s.demonstration_chooser]
    for name in names:
        print(f"## {name}: seeds {args.seeds}, {args.episodes} episodes each\n")
        if not args.skip_demonstrator:
            print(f"scripted demonstrator: {demonstrator_success(name, args.episodes, args.seeds)}")
        print(f"contextual replay:     {replay_success(name, args.episodes, args.seeds)}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
