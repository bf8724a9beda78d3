"""``ToolboxAssembly-v1`` benchmark: success of the demonstrator and of the contextual library,
random and masked episodes, and the cost of ``env.step`` over raw ``mj_step`` beside v0's.

In one run (each section printed as soon as it is measured):

* **demonstrator**: the scripted demonstrator in random v1 situations, each demonstrating a
  valid assembly chosen at random, no retries (target >= 98%);
* **replay**: the same kind of assembly replayed through ``gym.make("MPGrammar/
  ToolboxAssembly-v1")`` with its shipped contextual library (target >= 95%);
* **random / masked**: uniformly random primitives (all, or the feasible ones) until the episode
  ends: no exception, MuJoCo warning or NaN, and no item below the floor;
* **env.step / raw mj_step** for v0 and v1 side by side (``experiments.benchmarks.envs``'s
  measurement: the same control rows replayed from the same states; target <= 1.15).

Success rates with 95% Wilson intervals. Run: ``python -m experiments.benchmarks.toolbox_v1
[--episodes N] [--random-episodes N] [--primitives N] [--seed S]`` or ``mpgrammar bench
toolbox-v1``.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable, Sequence

from agents.evaluation import wilson_interval
from envs.toolbox.measure_v1 import (
    Episode,
    demonstrator_episodes,
    random_episodes,
    replay_episodes,
)


def summary(label: str, episodes: list[Episode], seconds: float) -> str:
    """One table row: successes with their Wilson interval, sanity, lowest item height."""
    n = len(episodes)
    wins = sum(e.success for e in episodes)
    low, high = wilson_interval(wins, n)
    reasons: dict[str, int] = {}
    for e in episodes:
        reasons[e.reason or "unfinished"] = reasons.get(e.reason or "unfinished", 0) + 1
    ends = ", ".join(f"{reason} {count}" for reason, count in sorted(reasons.items()))
    return (
        f"| {label} | {n} | {wins}/{n} = {wins / max(n, 1):.3f} [{low:.3f}, {high:.3f}] | "
        f"{sum(e.sane for e in episodes)}/{n} | {sum(e.in_world for e in episodes)}/{n} | "
        f"{min(e.lowest_item_z_m for e in episodes):.3f} | {ends} | {seconds:.0f} |"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=50, help="demonstrator and replay")
    parser.add_argument("--random-episodes", type=int, default=10, help="random and masked")
    parser.add_argument("--primitives", type=int, default=200, help="for env.step / raw")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-demonstrator", action="store_true")
    args = parser.parse_args(argv)
    print(
        "| episodes | n | success [95% Wilson] | sane physics | in the world "
        "| lowest item z (m) | ends | s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    n, n_random, seed = args.episodes, args.random_episodes, args.seed
    runs: list[tuple[str, Callable[[], list[Episode]]]] = [
        ("scripted demonstrator", lambda: demonstrator_episodes(n, seed)),
        ("replay (contextual library)", lambda: replay_episodes(n, seed)),
        ("random primitives", lambda: random_episodes(n_random, False, seed)),
        ("masked random primitives", lambda: random_episodes(n_random, True, seed)),
    ]
    if args.skip_demonstrator:
        runs = runs[1:]
    for label, run in runs:
        start = time.perf_counter()
        episodes = run()
        print(summary(label, episodes, time.perf_counter() - start), flush=True)
    from experiments.benchmarks.envs import step_over_raw

    print("\n| env | primitives | env steps/s | physics steps/primitive | env.step / raw mj_step |")
    print("|---|---|---|---|---|")
    for env_id in ("MPGrammar/ToolboxAssembly-v0", "MPGrammar/ToolboxAssembly-v1"):
        rate, per_primitive, ratio = step_over_raw(env_id, args.primitives)
        print(f"| {env_id} | {args.primitives} | {rate:.1f} | {per_primitive:.0f} | {ratio:.3f} |")
    load = os.getloadavg()
    print(f"\nload average: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; cores: {os.cpu_count()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
