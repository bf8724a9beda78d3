"""Contexts of the primitives in a scene: where the object a primitive acts on is.

A contextual primitive (``primitives.contextual``) is learned from demonstrations recorded across
randomised object poses, each paired with its context, and executed in the context observed now.
This module says, per task, what the contexts are, reads them from a scene, records
demonstrations with them, fits the contextual library, executes primitives in them, and displaces
objects by a chosen offset from their nominal places (to measure success against offset,
``experiments/benchmarks/object_offset.py``).

| task           | primitive    | context (m, world)                                           |
|----------------|--------------|--------------------------------------------------------------|
| `tictactoe`    | `pick_near`  | `stone_near.x`, `stone_near.y`: the near stone               |
| `tictactoe`    | `pick_far`   | `stone_far.x`, `stone_far.y`: the far stone                  |
| `tictactoe-v1` | `pick_near`  | `stone_near.x`, `stone_near.y`: the stone at the near source |
| `tictactoe-v1` | `pick_far`   | `stone_far.x`, `stone_far.y`: the stone at the far source    |
| `toolbox`      | `take_board` | `board.x`, `board.y`: the board presented at its slot        |
| `toolbox`      | `take_screw` | `screw.x`, `screw.y`: the screw presented at its slot        |

The other primitives take no context: their targets (the board cells, the handover tray, home)
do not move in these scenes, and the start-state conditioning of the executor already adapts
them to wherever the primitive before them ended. Orientation is not part of a context here: the
stones are symmetric cylinders and the v0 scenes do not turn the boards.

A task whose own reset randomises the objects (a ``-v1`` task) records its demonstrations in
that randomisation, each in a situation chosen by its ``demonstration_chooser``, and learns its
contextual library with :func:`record_and_learn_contextual` (its ``TaskSpec.recorder``, so
``mpgrammar demos TASK`` does this).

Each task's scene names its contexts (``Scene.supplies``, ``envs.supply``), says when a replay
succeeded (``Scene.replay_succeeded``) and hears of displaced objects
(``Scene.object_displaced``); this module holds no task of its own.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError
from envs.executor import PrimitiveExecutor
from envs.recording import (
    Demonstration,
    DemosOutput,
    fit_library,
    record_demonstrations,
    save_and_learn,
)
from envs.registry import get_task, load_entry_point, make_scene
from envs.scenes import Scene
from envs.supply import Supply
from primitives.library import Primitive, PrimitiveLibrary

#: Half-width of the uniform object jitter (each axis) of the recorded demonstrations: wider
#: than the 8 cm offsets measured, so that those are interpolated, not extrapolated.
RECORDING_JITTER_M = 0.08


def _supplies(task: str) -> tuple[Supply, ...]:
    scene_class = load_entry_point(get_task(task).scene_entry_point) if task else None
    supplies = getattr(scene_class, "supplies", ())
    if not supplies:
        raise EnvError(f"task {task!r}: its scene names no contexts (Scene.supplies)")
    return tuple(supplies)


def context_names(task: str) -> dict[str, tuple[str, ...]]:
    """Primitive -> the names of its context entries, for the contextual primitives of ``task``."""
    return {supply.primitive: supply.context_names for supply in _supplies(task)}


def scene_context(scene: Scene, name: str) -> NDArray[np.float64] | None:
    """The context of primitive ``name`` in the scene's current state, or None if it has none.

    Args:
        scene: a scene whose ``supplies`` name its contexts.
        name: the primitive.

    Returns:
        (2,) the xy (m, world) of the object the primitive acts on (``Supply.context``; (3,)
        with its yaw for a supply ``with_yaw``), or None.
    """
    for supply in scene.supplies:
        if supply.primitive == name:
            return supply.context(scene)
    return None


def primitive_context(scene: Scene, primitive: Primitive) -> NDArray[np.float64] | None:
    """The context to execute ``primitive`` in: the scene's, if the primitive is contextual.

    Raises:
        EnvError: the primitive was learned with a context the scene does not supply.
    """
    if primitive.context is None:
        return None
    supplied = context_names(scene.task).get(primitive.name)
    if supplied != primitive.context.names:
        raise EnvError(
            f"primitive {primitive.name!r} was learned in the context "
            f"({', '.join(primitive.context.names)}), but the {scene.task} scene supplies "
            f"{'none' if supplied is None else '(' + ', '.join(supplied) + ')'}"
        )
    return scene_context(scene, primitive.name)


def execute_in_context(executor: PrimitiveExecutor, name: str) -> int:
    """Execute primitive ``name`` in the context the scene supplies for it (none for a
    non-contextual primitive).

    Returns:
        The number of physics steps taken.
    """
    context = primitive_context(executor.scene, executor.primitive(name))
    return executor.execute(name, context)


def record_contextual_demonstrations(
    task: str,
    n_demos: int,
    seed: int = 0,
    object_jitter_m: float = RECORDING_JITTER_M,
    progress: Callable[[int, int, tuple[str, ...]], None] | None = None,
) -> list[Demonstration]:
    """Record demonstrations of ``task`` across randomised object poses, with their contexts.

    Args:
        task: the task.
        n_demos: how many, cycling through its sequences (the object-offset benchmark's
            counts: ``experiments.benchmarks.object_offset.RECORDING_DEMOS``).
        seed: seeds the scene's jitter and the demonstrator's noise.
        object_jitter_m: half-width of the uniform object jitter per axis.
        progress: called after each demonstration (see ``record_demonstrations``).
    """
    return record_demonstrations(
        task, n_demos, seed, progress, object_jitter_m=object_jitter_m, context=scene_context
    )


def record_and_learn_contextual(
    task: str,
    n_demos: int,
    seed: int,
    out_dir: str | Path,
    progress: Callable[[int, int, tuple[str, ...]], None] | None = None,
    object_jitter_m: float | None = None,
    situations: str = "",
) -> DemosOutput:
    """``envs.recording.record_and_learn`` for a task whose own reset randomises the objects
    (a ``-v1`` task, ``TaskSpec.recorder``): the demonstrations are recorded in the scene's own
    randomisation with each primitive's context, and the library is contextual.

    Writes the files of ``record_and_learn``; the trajectories file holds the contexts.

    Args:
        object_jitter_m: the scene reset's ``object_jitter_m`` (None: the scene's default).
        situations: how the situations were drawn, for the DEMOS file's comment (empty: "with
            contexts").

    Raises:
        EnvError: bad task or count, or a demonstration keeps failing in physics.
        OSError: ``out_dir`` cannot be written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    demos = record_demonstrations(
        task, n_demos, seed, progress, object_jitter_m=object_jitter_m, context=scene_context
    )
    comment = f"{n_demos} scripted {task} demonstrations in MuJoCo, {situations or 'with contexts'}"
    comment += f" (seed {seed})"
    return save_and_learn(task, demos, comment, out, context_names=context_names(task), seed=seed)


def fit_contextual_library(
    task: str, demos: list[Demonstration], **fit_options: Any
) -> PrimitiveLibrary:
    """The library of ``demos`` (``envs.recording.fit_library``), its contextual primitives
    named by :func:`context_names`."""
    return fit_library(demos, context_names=context_names(task), **fit_options)


class ObjectOffsets:
    """Displaces each object waiting at a supply by ``offset_m`` in a random direction.

    Call :meth:`apply` after ``scene.reset`` and after every primitive: each object that has
    newly appeared at a supply (the toolbox's dispenser presents items as others leave) is moved
    to its supply's nominal place plus ``offset_m`` along a direction drawn uniformly from
    ``rng``; its height and orientation are kept and it is at rest.

    Args:
        scene: the scene (reset with ``object_jitter_m=0`` for exact offsets).
        offset_m: the distance from the nominal place.
        rng: the source of the directions.
    """

    def __init__(self, scene: Scene, offset_m: float, rng: np.random.Generator) -> None:
        self.scene = scene
        self.offset_m = offset_m
        self.rng = rng
        self._placed: dict[str, str] = {}

    def apply(self) -> None:
        """Displace the objects that appeared at a supply since the last call."""
        scene = self.scene
        moved = False
        for supply in scene.supplies:
            body = supply.body(scene)
            if self._placed.get(supply.name) == body:
                continue
            angle = self.rng.uniform(0.0, 2 * np.pi)
            xy = supply.nominal_xy(scene) + self.offset_m * np.array([np.cos(angle), np.sin(angle)])
            joint = scene.model.body(body).jntadr[0]
            adr, dof = scene.model.jnt_qposadr[joint], scene.model.jnt_dofadr[joint]
            scene.data.qpos[adr : adr + 2] = xy
            scene.data.qvel[dof : dof + 6] = 0.0
            scene.object_displaced(supply, xy.copy())
            self._placed[supply.name] = body
            moved = True
        if moved:
            mujoco.mj_forward(scene.model, scene.data)


def replay_succeeded(scene: Scene, sequence: tuple[str, ...]) -> bool:
    """Whether a demonstrated ``sequence`` just executed in ``scene`` did what it shows (the
    scene's ``replay_succeeded``), with no MuJoCo warning."""
    if sum(warning.number for warning in scene.data.warning):
        return False
    return scene.replay_succeeded(sequence)


def success_against_offset(
    task: str,
    libraries: Mapping[str, tuple[PrimitiveLibrary, bool]],
    offsets_m: tuple[float, ...],
    episodes: int,
    seed: int = 0,
) -> dict[str, list[int]]:
    """Successful replays of the demonstrated sequences with objects displaced by each offset.

    Episode ``e`` replays the task's demonstrated sequence ``e % n`` from ``scene.reset`` with no
    jitter, objects displaced by :class:`ObjectOffsets` with directions from
    ``default_rng((seed, e))``: every library meets the same situations (a paired comparison).

    Args:
        task: the task.
        libraries: label -> (library, whether to execute its primitives in their contexts).
        offsets_m: the offsets.
        episodes: episodes per offset and library.
        seed: seeds the directions.

    Returns:
        label -> successes per offset (out of ``episodes``).
    """
    scene = make_scene(task, object_jitter_m=0.0)
    sequences = get_task(task).demonstrations
    results: dict[str, list[int]] = {}
    for label, (library, in_context) in libraries.items():
        executor = PrimitiveExecutor(scene, library)
        counts = []
        for offset in offsets_m:
            successes = 0
            for episode in range(episodes):
                rng = np.random.default_rng((seed, episode))
                scene.reset(rng)
                offsets = ObjectOffsets(scene, offset, rng)
                offsets.apply()
                sequence = sequences[episode % len(sequences)]
                for name in sequence:
                    if in_context:
                        execute_in_context(executor, name)
                    else:
                        executor.execute(name)
                    offsets.apply()
                successes += replay_succeeded(scene, sequence)
            counts.append(successes)
        results[label] = counts
    return results
