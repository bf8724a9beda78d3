"""Kitchen benchmark: a primitive step over the raw physics of the kitchen steps it executes.

In one run:

* **primitive step / raw physics** (target <= 1.2): demonstrated sequences (random valid orders
  of 4 subtasks, seeded) executed through ``MPGrammar/KitchenPrimitives-v0``. Before every step
  the physics state is copied; during it the position targets that each kitchen step gave the
  actuators are recorded (``data.ctrl`` after ``KitchenEnv.step``; the recording is inside the
  timed step, so it counts against us); after it the same targets are replayed from the copy on
  a scratch ``MjData``, timing only ``mujoco.mj_step(model, data, nstep=40)`` per kitchen step.
  Everything else, the ProMP conditioning, the controller, the kitchen's own ``step`` (its
  noise, joint lookups, ``mj_rnePostConstraint``, reward) and the feasibility mask, is overhead.
  The replay must end where the step ended (checked), so both sides did the same physics.
* **control rate**: the same tracking reference (every joint 0.3 rad out and back in 4 s)
  followed with the robot's ``frame_skip`` at 10, 20, 40 (the kitchen's own) and 80 physics
  steps per control update: the tracking error, and the time of ``KitchenEnv.step`` alone and
  with the controller over the raw physics at that rate.

Each time is the minimum over 3 identical runs (per primitive, per control update).

Wall clock with ``time.perf_counter``; the load average is printed beside the tables, since other
processes share the cores. Run: ``python -m experiments.benchmarks.kitchen`` or
``mpgrammar bench kitchen``.

``python -m experiments.benchmarks.kitchen success --demos N --seed S`` measures instead how
often each subtask is completed (Wilson 95% intervals): by the scripted demonstrator over ``N``
recorded demonstrations (random 4-subtask sets and valid orders from seed ``S``; failed
attempts kept), and by the learned library (the shipped one, or ``--library``) replaying each
of those sequences through the env from a reset (seed ``S + i`` for sequence ``i``).

``python -m experiments.benchmarks.kitchen observation`` alternates the step / raw measurement
(2 episodes) with the kitchen robot's own observation and the scene's indexed one, twice.

``python -m experiments.benchmarks.kitchen pipeline --episodes N --seed S`` runs the pipeline's
last steps: a grammar induced from three demonstrated orders (:data:`PIPELINE_ORDERS`, together
showing every subtask), executed as the masked PCFG policy on ``N`` random 4-subtask sets.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass
from typing import Any, cast

import gymnasium as gym
import mujoco
import numpy as np

from agents.evaluation import wilson_interval
from agents.induction import paper_settings
from agents.pcfg_policy import PCFGPolicy
from envs.demonstrator import minimum_jerk
from envs.kitchen.env import KitchenPrimitivesEnv
from envs.kitchen.logic import (
    DEMONSTRATED_ORDERS,
    SUBTASKS,
    random_order,
    subtask_blocks,
    task_sequence,
    valid_sequences,
)
from envs.kitchen.recording import record_demonstrations
from envs.kitchen.scene import KitchenScene
from grammar.earley import EarleyParser
from grammar.induction import induce
from grammar.model import Grammar

ENV_ID = "MPGrammar/KitchenPrimitives-v0"
_clock = time.process_time
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _kitchen_env(**kwargs: Any) -> KitchenPrimitivesEnv:
    return cast(KitchenPrimitivesEnv, gym.make(ENV_ID, **kwargs).unwrapped)


class _Recorder:
    """Wraps ``kitchen.step``: the actuators' targets after each step, the CPU time inside it."""

    def __init__(self, kitchen: Any) -> None:
        self.targets: list[np.ndarray] = []
        self.kitchen_s = 0.0
        self._step = kitchen.step
        self._data = kitchen.data
        kitchen.step = self

    def __call__(self, action: np.ndarray) -> Any:
        start = _clock()
        result = self._step(action)
        self.kitchen_s += _clock() - start
        self.targets.append(self._data.ctrl.copy())
        return result


def _replay(
    model: mujoco.MjModel,
    scratch: mujoco.MjData,
    state: np.ndarray,
    targets: list[np.ndarray],
    frame_skip: int,
) -> float:
    """Seconds of ``mj_step`` replaying ``targets`` from ``state`` on ``scratch``."""
    mujoco.mj_setState(model, scratch, state, _STATE)
    seconds = 0.0
    for row in targets:
        scratch.ctrl[:] = row
        start = _clock()
        mujoco.mj_step(model, scratch, nstep=frame_skip)
        seconds += _clock() - start
    return seconds


@dataclass(frozen=True)
class StepRow:
    primitives: int
    kitchen_steps: int
    step_s: float
    kitchen_s: float
    raw_s: float
    first_ratio: float
    successes: int
    episodes: int

    @property
    def ratio(self) -> float:
        return self.step_s / self.raw_s


def step_over_raw(
    episodes: int = 4,
    seed: int = 0,
    repeats: int = 3,
    n_tasks: int = 4,
    own_observation: bool = False,
) -> StepRow:
    """Time ``episodes`` demonstrated episodes step by step against their raw physics.

    The same episodes run ``repeats`` times (they are deterministic: checked); each primitive's
    step and replay times are the minima over the repeats, which drops the time other processes
    took the core (``first_ratio`` is the plain ratio of the first repeat). With
    ``own_observation`` the kitchen's robot observes through its own ``_get_obs`` (joint lookups
    by name) instead of the scene's indexed one (``envs.kitchen.scene``).
    """
    env = _kitchen_env()
    scene = env.scene
    if own_observation:
        del scene.robot._get_obs  # the instance's indexed version; the class's method remains
    model, data = env.model, env.data
    scratch = mujoco.MjData(model)
    state = np.empty(mujoco.mj_stateSize(model, _STATE))
    recorder = _Recorder(scene.kitchen)
    targets = recorder.targets
    frame_skip = scene.physics_steps_per_update
    step_times: list[list[float]] = []
    kitchen_times: list[list[float]] = []
    raw_times: list[list[float]] = []
    ends: list[list[bytes]] = []
    kitchen_steps = successes = 0
    for _ in range(repeats):
        rng = np.random.default_rng(seed)
        step_times.append([])
        kitchen_times.append([])
        raw_times.append([])
        ends.append([])
        kitchen_steps = successes = 0
        for episode in range(episodes):
            order = random_order(rng, n_tasks)
            env.reset(seed=seed + episode, options={"tasks": list(order)})
            info: dict[str, Any] = {}
            for name in task_sequence(order):
                mujoco.mj_getState(model, data, state, _STATE)
                targets.clear()
                recorder.kitchen_s = 0.0
                start = _clock()
                _, _, _, _, info = env.step(env.primitive_names.index(name))
                step_times[-1].append(_clock() - start)
                kitchen_times[-1].append(recorder.kitchen_s)
                kitchen_steps += len(targets)
                raw_times[-1].append(_replay(model, scratch, state, targets, frame_skip))
                if not np.array_equal(scratch.qpos, data.qpos):
                    raise RuntimeError(f"{name}: the replay did other physics than the step")
                ends[-1].append(data.qpos.tobytes())
            successes += bool(info.get("is_success"))
    env.close()
    if any(run != ends[0] for run in ends):
        raise RuntimeError("the repeats did different physics")
    steps, raws = np.min(step_times, axis=0), np.min(raw_times, axis=0)
    first = sum(step_times[0]) / sum(raw_times[0])
    kitchen = float(np.min(kitchen_times, axis=0).sum())
    return StepRow(
        len(steps),
        kitchen_steps,
        float(steps.sum()),
        kitchen,
        float(raws.sum()),
        first,
        successes,
        episodes,
    )


@dataclass(frozen=True)
class RateRow:
    frame_skip: int
    control_dt: float
    tracking_error_rad: float
    kitchen_over_raw: float
    step_over_raw: float


def control_rate(frame_skip: int, repeats: int = 3) -> RateRow:
    """Track the reference at ``frame_skip`` physics steps per control update.

    The same tracking runs ``repeats`` times from the same reset; per control update the
    minimum time over the repeats counts (as in :func:`step_over_raw`).
    """
    scene = KitchenScene()
    scene.robot.frame_skip = frame_skip  # KitchenEnv's constructor accepts 40-43 only
    scene.physics_steps_per_update = frame_skip
    scene.control_dt = float(scene.robot.dt)
    model, data = scene.model, scene.data
    scratch = mujoco.MjData(model)
    state = np.empty(mujoco.mj_stateSize(model, _STATE))
    recorder = _Recorder(scene.kitchen)
    targets = recorder.targets
    n = max(2, round(2.0 / scene.control_dt))
    step_times, raw_times = np.empty((repeats, 2 * n)), np.empty((repeats, 2 * n))
    kitchen_times = np.empty((repeats, 2 * n))
    error = 0.0
    for repeat in range(repeats):
        scene.reset(np.random.default_rng(0))
        start_state = scene.robot_state()
        out = start_state[:7] + np.array([0.3, 0.3, 0.3, -0.3, 0.3, 0.3, 0.3])
        path = np.vstack(
            [minimum_jerk(start_state[:7], out, n), minimum_jerk(out, start_state[:7], n)]
        )
        reference = np.empty((len(path) + 1, 8))
        reference[0], reference[1:, :7], reference[1:, 7] = start_state, path, start_state[7]
        states = np.empty((len(path), 8))
        for i in range(len(path)):
            mujoco.mj_getState(model, data, state, _STATE)
            targets.clear()
            recorder.kitchen_s = 0.0
            begin = _clock()
            scene.track(reference[i : i + 2], states[i : i + 1])
            step_times[repeat, i] = _clock() - begin
            kitchen_times[repeat, i] = recorder.kitchen_s
            raw_times[repeat, i] = _replay(model, scratch, state, targets, frame_skip)
        error = max(error, float(np.abs(states[:, :7] - path).max()))
    raw = raw_times.min(axis=0).sum()
    ratio = float(step_times.min(axis=0).sum() / raw)
    return RateRow(
        frame_skip, scene.control_dt, error, float(kitchen_times.min(axis=0).sum() / raw), ratio
    )


def observation_ab(pairs: int = 2, episodes: int = 2) -> list[tuple[str, StepRow]]:
    """:func:`step_over_raw` with the kitchen's own observation and with the indexed one,
    alternated ``pairs`` times in this process (same episodes, same physics)."""
    rows = []
    for _ in range(pairs):
        for label, own in (("kitchen's own _get_obs", True), ("indexed (the env's)", False)):
            rows.append((label, step_over_raw(episodes, own_observation=own)))
    return rows


def format_observation_ab(rows: list[tuple[str, StepRow]]) -> str:
    lines = [
        "| robot observation | primitive step / raw physics | KitchenEnv.step calls / raw |",
        "|---|---|---|",
    ]
    for label, row in rows:
        lines.append(f"| {label} | {row.ratio:.3f} | {row.kitchen_s / row.raw_s:.3f} |")
    return "\n".join(lines)


def format_tables(step: StepRow, rates: list[RateRow]) -> str:
    lines = [
        "| episodes (4 subtasks) | successes | primitives | kitchen steps | primitives per CPU s "
        "| primitive step / raw physics | its KitchenEnv.step calls / raw physics "
        "| step / raw, first of the 3 runs |",
        "|---|---|---|---|---|---|---|---|",
        f"| {step.episodes} | {step.successes} | {step.primitives} | {step.kitchen_steps} | "
        f"{step.primitives / step.step_s:.2f} | {step.ratio:.3f} | "
        f"{step.kitchen_s / step.raw_s:.3f} | {step.first_ratio:.3f} |",
        "",
        "| frame_skip | control period | max tracking error | KitchenEnv.step / raw physics "
        "| controller + KitchenEnv.step / raw physics |",
        "|---|---|---|---|---|",
    ]
    for row in rates:
        lines.append(
            f"| {row.frame_skip} | {1000 * row.control_dt:.0f} ms | "
            f"{1000 * row.tracking_error_rad:.1f} mrad | {row.kitchen_over_raw:.3f} | "
            f"{row.step_over_raw:.3f} |"
        )
    return "\n".join(lines)


@dataclass(frozen=True)
class Rates:
    """Per subtask ``(completed, attempted)``, and whole episodes ``(succeeded, run)``."""

    subtasks: dict[str, tuple[int, int]]
    episodes: tuple[int, int]


def _rates(runs: list[tuple[tuple[str, ...], tuple[str, ...], bool]]) -> Rates:
    """From ``(order, completed, success)`` per episode."""
    counts = {subtask: [0, 0] for subtask in SUBTASKS}
    for order, completed, _ in runs:
        for subtask in order:
            counts[subtask][0] += subtask in completed
            counts[subtask][1] += 1
    successes = sum(success for *_, success in runs)
    return Rates({s: (c[0], c[1]) for s, c in counts.items()}, (successes, len(runs)))


def success_rates(n_demos: int, seed: int, library: str | None = None) -> tuple[Rates, Rates]:
    """(scripted demonstrator, learned library replaying its sequences); see the docstring."""
    runs = record_demonstrations(n_demos, seed, keep_failures=True)
    scripted = _rates([(run.order, run.completed, run.success) for run in runs])
    env = _kitchen_env(library_path=library)
    replays = []
    for i, run in enumerate(runs):
        env.reset(seed=seed + i, options={"tasks": list(run.order)})
        info: dict[str, Any] = {}
        for name in task_sequence(run.order):
            _, _, terminated, truncated, info = env.step(env.primitive_names.index(name))
            if terminated or truncated:
                break
        completed = tuple(info["episode_task_completions"])
        replays.append((run.order, completed, bool(info["is_success"])))
    env.close()
    return scripted, _rates(replays)


def format_rates(scripted: Rates, replayed: Rates) -> str:
    def cell(successes: int, trials: int) -> str:
        low, high = wilson_interval(successes, trials)
        return f"{successes}/{trials} = {successes / max(trials, 1):.0%} [{low:.2f}, {high:.2f}]"

    lines = [
        "| subtask | scripted demonstrator | learned library, replayed |",
        "|---|---|---|",
    ]
    for subtask in SUBTASKS:
        lines.append(
            f"| {subtask} | {cell(*scripted.subtasks[subtask])} | "
            f"{cell(*replayed.subtasks[subtask])} |"
        )
    lines.append(f"| whole episodes | {cell(*scripted.episodes)} | {cell(*replayed.episodes)} |")
    return "\n".join(lines)


#: Three demonstrated orders that together show every subtask (the pipeline's demonstrations).
PIPELINE_ORDERS = DEMONSTRATED_ORDERS


@dataclass(frozen=True)
class PipelineResult:
    grammar: Grammar
    accepted: int
    language: int
    successes: int
    episodes: int
    new_sets: int
    new_set_successes: int
    mean_return: float
    endings: dict[str, int]


def pipeline(
    episodes: int, seed: int, iterations: int = 400, per_subtask: bool = False
) -> PipelineResult:
    """Induce a grammar from :data:`PIPELINE_ORDERS` and run it as the masked PCFG policy.

    The induction has the paper's toolbox settings (``agents.induction.paper_settings``), merges
    restricted by the shipped library's ``can_follow``; episode ``i`` resets with seed
    ``seed + i`` (a random 4-subtask set). With ``per_subtask``, each demonstration is cut where
    the hand is back home, so the grammar learns subtasks rather than whole episodes (the policy
    begins a new sentence when one ends).
    """
    env = _kitchen_env()
    follow = env.library.follow_relation()
    if per_subtask:
        demos = list(subtask_blocks(PIPELINE_ORDERS))
    else:
        demos = [task_sequence(order) for order in PIPELINE_ORDERS]
    settings = paper_settings("toolbox", seed, iterations, can_follow=follow)
    grammar = induce(demos, settings).grammar
    parser = EarleyParser(grammar)
    language = valid_sequences(4)
    terminals = set(grammar.terminals)

    def accepts(sequence: tuple[str, ...]) -> bool:
        if not set(sequence) <= terminals:
            return False
        if per_subtask:  # a sequence of sentences, one per subtask
            blocks = [sequence[i : i + 5] for i in range(0, len(sequence), 5)]
            return all(parser.parse(block).parse_count > 0 for block in blocks)
        return parser.parse(sequence).parse_count > 0

    accepted = sum(accepts(sequence) for sequence in language)
    policy = PCFGPolicy(grammar, env.primitive_names, rng=np.random.default_rng(seed))
    demonstrated_sets = {frozenset(order) for order in PIPELINE_ORDERS}
    successes = new_sets = new_set_successes = 0
    returns = []
    endings: dict[str, int] = {}
    for episode in range(episodes):
        obs, info = env.reset(seed=seed + episode)
        new = frozenset(info["tasks"]) not in demonstrated_sets
        state, start, done, total = None, True, False, 0.0
        while not done:
            action, state = policy.predict(
                obs, state, np.array([start]), action_masks=env.action_masks()
            )
            start = False
            obs, reward, terminated, truncated, info = env.step(int(action))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
        ending = info["reason"] or ("truncated" if truncated else "")
        endings[ending] = endings.get(ending, 0) + 1
        successes += bool(info["is_success"])
        new_sets += new
        new_set_successes += new and bool(info["is_success"])
    env.close()
    return PipelineResult(
        grammar,
        int(accepted),
        len(language),
        successes,
        episodes,
        new_sets,
        new_set_successes,
        float(np.mean(returns)),
        endings,
    )


def format_pipeline(result: PipelineResult) -> str:
    low, high = wilson_interval(result.successes, result.episodes)
    return "\n".join(
        [
            str(result.grammar),
            "",
            f"the grammar accepts {result.accepted} of the {result.language} valid sequences",
            f"masked PCFG policy: {result.successes}/{result.episodes} episodes succeed "
            f"[{low:.2f}, {high:.2f}], mean return {result.mean_return:.2f} of 4 subtasks; "
            f"{result.new_sets} episodes asked a set never demonstrated, "
            f"{result.new_set_successes} of them succeeded; episodes ended by "
            + ", ".join(f"{reason}: {n}" for reason, n in sorted(result.endings.items())),
        ]
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.benchmarks.kitchen")
    sub = parser.add_subparsers(dest="what")
    success = sub.add_parser("success", help="per-subtask success of demonstrator and library")
    success.add_argument("--demos", type=int, default=50)
    success.add_argument("--seed", type=int, default=1)
    success.add_argument("--library", default=None, help="library file (default: shipped)")
    pipe = sub.add_parser("pipeline", help="grammar from 3 orders, PCFG policy on random sets")
    pipe.add_argument("--episodes", type=int, default=30)
    pipe.add_argument("--seed", type=int, default=0)
    pipe.add_argument("--iterations", type=int, default=400)
    pipe.add_argument(
        "--per-subtask", action="store_true", help="cut the demonstrations where the hand is home"
    )
    ab = sub.add_parser("observation", help="step / raw: the kitchen's own observation, ours")
    ab.add_argument("--pairs", type=int, default=2)
    args = parser.parse_args(argv)
    if args.what == "observation":
        print(format_observation_ab(observation_ab(args.pairs)))
        load = os.getloadavg()
        print(f"\nload average during the run: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
        return 0
    if args.what == "pipeline":
        result = pipeline(args.episodes, args.seed, args.iterations, args.per_subtask)
        print(format_pipeline(result))
        return 0
    if args.what == "success":
        print(format_rates(*success_rates(args.demos, args.seed, args.library)))
        return 0
    step = step_over_raw()
    rates = [control_rate(frame_skip) for frame_skip in (10, 20, 40, 80)]
    print(format_tables(step, rates))
    load = os.getloadavg()
    print(f"\nload average during the run: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"cores: {os.cpu_count()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
