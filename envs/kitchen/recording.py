"""Recording scripted kitchen demonstrations and learning the kitchen's primitive library.

Each demonstration does a random set of subtasks (``n_tasks`` of the seven, uniformly) in a
random valid order (``envs.kitchen.logic.random_order``) from a kitchen reset, recorded as the
other tasks record theirs (``envs.recording.Demonstration``: the robot state at every control
update, cut at the primitive boundaries and labelled), so the shared ``fit_library`` and the
trajectory file format apply unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from envs.errors import EnvError
from envs.kitchen.demonstration import KitchenDemonstrator
from envs.kitchen.logic import (
    DEMONSTRATED_ORDERS,
    blocked_subtasks,
    feasible_mask,
    random_order,
    subtask_blocks,
    task_sequence,
)
from envs.kitchen.scene import KitchenScene
from envs.recording import (
    Demonstration,
    DemosOutput,
    physics_steps_since_reset,
    save_and_learn,
)
from envs.registry import ComparisonDemonstrations

TASK = "kitchen"


@dataclass(frozen=True)
class DemonstrationRun:
    """One recorded demonstration and what it achieved.

    Attributes:
        demonstration: the recording.
        order: the subtasks in the order demonstrated.
        completed: the subtasks the kitchen counted as completed, in order.
        infeasible: the primitives that the env's feasibility mask would have refused when
            the demonstrator ran them (a gripper that could not open against a handle, say).
        success: every subtask of ``order`` completed, every primitive feasible, the hand back
            home and open, and no MuJoCo warning.
    """

    demonstration: Demonstration
    order: tuple[str, ...]
    completed: tuple[str, ...]
    infeasible: tuple[str, ...]
    success: bool


def record_demonstration(
    scene: KitchenScene, order: tuple[str, ...], rng: np.random.Generator
) -> DemonstrationRun:
    """Reset ``scene`` and demonstrate the subtasks of ``order`` in physics.

    Raises:
        EnvError: a planned pose is out of the arm's reach.
    """
    scene.reset(rng)
    demonstrator = KitchenDemonstrator(scene, rng)
    sequence = task_sequence(order)
    parts = [scene.robot_state()[None]]
    boundaries = [0]
    infeasible = []
    for name in sequence:
        completed = scene.completed()
        remaining = [s for s in order if s not in completed]
        mask = feasible_mask((name,), scene.hand(), remaining, blocked_subtasks(completed))
        if not mask[0]:
            infeasible.append(name)
        states = demonstrator.demonstrate(name)
        parts.append(states[1:])
        boundaries.append(boundaries[-1] + len(states) - 1)
    demo = Demonstration(
        sequence,
        np.concatenate(parts),
        np.array(boundaries),
        scene.control_dt,
        physics_steps=physics_steps_since_reset(scene.model, scene.data),
    )
    completed = scene.completed()
    warnings = sum(w.number for w in scene.data.warning)
    finished = scene.hand_at_home() and scene.gripper_open() and not warnings
    success = set(order) <= set(completed) and finished and not infeasible
    return DemonstrationRun(demo, order, completed, tuple(infeasible), success)


def record_orders(
    orders: tuple[tuple[str, ...], ...], seed: int, max_attempts_per_demo: int = 5
) -> list[DemonstrationRun]:
    """Record one successful demonstration of each order (failed attempts redone, their
    physics charged to the kept demonstration, as in :func:`record_demonstrations`).

    Raises:
        EnvError: a demonstration keeps failing.
    """
    rng = np.random.default_rng(seed)
    scene = KitchenScene()
    runs = []
    for order in orders:
        attempts = [record_demonstration(scene, order, rng)]
        while not attempts[-1].success:
            if len(attempts) == max_attempts_per_demo:
                raise EnvError(f"{TASK}: the demonstration of {order} failed {len(attempts)} times")
            attempts.append(record_demonstration(scene, order, rng))
        spent = sum(run.demonstration.physics_steps for run in attempts)
        demo = replace(attempts[-1].demonstration, physics_steps=spent)
        runs.append(replace(attempts[-1], demonstration=demo))
    return runs


def comparison_demonstrations(seed: int = 0) -> ComparisonDemonstrations:
    """``compare``'s kitchen demonstrations: :data:`DEMONSTRATED_ORDERS` recorded in physics
    (seed ``seed``), cut per subtask as the pipeline benchmark cuts them (12 sequences from 3
    episodes), with the physics steps of the recording."""
    runs = record_orders(DEMONSTRATED_ORDERS, seed)
    blocks = subtask_blocks(DEMONSTRATED_ORDERS)
    recorded = tuple(label for run in runs for label in run.demonstration.labels)
    if recorded != tuple(label for block in blocks for label in block):
        raise EnvError("the recorded kitchen demonstrations are not the demonstrated orders")
    physics_steps = sum(run.demonstration.physics_steps for run in runs)
    return ComparisonDemonstrations(blocks, len(runs), physics_steps)


def record_demonstrations(
    n_demos: int,
    seed: int,
    n_tasks: int = 4,
    progress: Callable[[int, int, DemonstrationRun], None] | None = None,
    max_attempts_per_demo: int = 5,
    keep_failures: bool = False,
) -> list[DemonstrationRun]:
    """Record ``n_demos`` demonstrations of random subtask sets and orders.

    A demonstration that fails in physics (a slipped grasp, a door not opened far enough) is
    redone from a fresh reset with fresh noise, as a teacher would redo it, unless
    ``keep_failures`` (for measuring the demonstrator: every attempt is then returned).

    Raises:
        EnvError: bad arguments, or a demonstration keeps failing.
    """
    if n_demos < 1:
        raise EnvError(f"--n must be at least 1, got {n_demos}")
    if seed < 0:
        raise EnvError(f"--seed must be a non-negative integer, got {seed}")
    rng = np.random.default_rng(seed)
    scene = KitchenScene()
    runs: list[DemonstrationRun] = []
    while len(runs) < n_demos:
        order = random_order(rng, n_tasks)
        attempts = [record_demonstration(scene, order, rng)]
        while not (attempts[-1].success or keep_failures):
            if len(attempts) == max_attempts_per_demo:
                raise EnvError(f"{TASK}: demonstration {len(runs)} failed {len(attempts)} times")
            attempts.append(record_demonstration(scene, order, rng))
        if keep_failures:
            runs.extend(attempts)
        else:  # the physics of discarded attempts is charged to the kept demonstration
            spent = sum(run.demonstration.physics_steps for run in attempts)
            demo = replace(attempts[-1].demonstration, physics_steps=spent)
            runs.append(replace(attempts[-1], demonstration=demo))
        if progress is not None:
            progress(len(runs), n_demos, runs[-1])
    return runs


def record_and_learn(
    n_demos: int,
    seed: int,
    out_dir: str | Path,
    n_tasks: int = 4,
    progress: Callable[[int, int, DemonstrationRun], None] | None = None,
) -> DemosOutput:
    """Record ``n_demos`` kitchen demonstrations, save them and the learned library.

    Writes ``<out_dir>/kitchen.demos`` (DEMOS text format: one demonstration per line),
    ``kitchen_trajectories.npz`` (``envs.recording.save_trajectories``), ``kitchen_library.npz``
    (``PrimitiveLibrary.save``) and ``kitchen.follow`` (its follow relation).

    Raises:
        EnvError: bad arguments, or a demonstration keeps failing in physics.
        OSError: ``out_dir`` cannot be written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)  # before recording: a bad --out fails at once
    runs = record_demonstrations(n_demos, seed, n_tasks, progress)
    header = (
        f"{n_demos} scripted kitchen demonstrations in FrankaKitchen-v1 (seed {seed}): "
        f"{n_tasks} random subtasks each, in a random valid order"
    )
    return save_and_learn(TASK, [run.demonstration for run in runs], header, out, seed=seed)


def record_task(
    task: str,
    n_demos: int,
    seed: int,
    out_dir: str | Path,
    progress: Callable[[int, int, tuple[str, ...]], None] | None = None,
) -> DemosOutput:
    """:func:`record_and_learn` with the signature of the registry's recorders
    (``TaskSpec.recorder``): ``progress`` gets each demonstration's primitives."""
    if task != TASK:
        raise EnvError(f"the kitchen recorder records {TASK!r}, not {task!r}")

    def report(done: int, total: int, run: DemonstrationRun) -> None:
        if progress is not None:
            progress(done, total, run.demonstration.labels)

    return record_and_learn(n_demos, seed, out_dir, progress=report)
