"""Recording whole-task demonstrations in physics, segmenting them, and learning the library.

This is the data a user would have after kinesthetic teaching and segmentation: for each task
demonstration the robot state (7 arm joint positions and the commanded gripper opening) at every
control update, cut at the primitive boundaries and labelled with the primitives' names.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.demonstrator import ScriptedDemonstrator
from envs.errors import EnvError
from envs.registry import get_task, load_entry_point, make_scene
from envs.scenes import Scene
from grammar.demos import write_demos
from grammar.files import write_text_file
from mpgrammar.errors import MPGrammarError
from mpgrammar.files import atomic_write, parse_json
from primitives._npzio import check_npz_members
from primitives.library import PrimitiveLibrary, Segment

_FILE_VERSION = 1


@dataclass(frozen=True)
class Demonstration:
    """One recorded task demonstration.

    Attributes:
        labels: the primitives' names, in execution order.
        states: (n_samples, 8) robot state at every control update (``Scene.robot_state``).
        boundaries: (len(labels) + 1,) sample indices; primitive ``i`` spans samples
            ``boundaries[i]`` to ``boundaries[i + 1]`` inclusive (neighbours share a sample).
        control_dt: seconds between samples.
        contexts: per primitive, its context when it started (``envs.contexts``; None for a
            primitive without one), or None when no contexts were recorded.
        physics_steps: ``mj_step`` calls spent obtaining this demonstration, the attempts a
            teacher discarded before it included (0 when unknown, e.g. read from a file).
    """

    labels: tuple[str, ...]
    states: NDArray[np.float64]
    boundaries: NDArray[np.int64]
    control_dt: float
    contexts: tuple[NDArray[np.float64] | None, ...] | None = None
    physics_steps: int = 0

    def segments(self) -> list[tuple[str, Segment]]:
        """The labelled primitive segments (with their contexts, if recorded)."""
        out = []
        for i, label in enumerate(self.labels):
            part = self.states[self.boundaries[i] : self.boundaries[i + 1] + 1]
            duration = (len(part) - 1) * self.control_dt
            context = None if self.contexts is None else self.contexts[i]
            segment = Segment(part[:, :7], part[:, 7], duration, context)
            out.append((label, segment))
        return out


#: A primitive's context in a scene's current state (``envs.contexts.scene_context``).
ContextFunction = Callable[[Scene, str], NDArray[np.float64] | None]
#: ``(scene, rng) -> primitives``: a sequence valid in the scene's situation (after a reset).
SequenceChooser = Callable[[Scene, np.random.Generator], tuple[str, ...]]


def physics_steps_since_reset(model: Any, data: Any) -> int:
    """``mj_step`` calls made on ``data`` since its last reset (its simulated time / timestep)."""
    return round(float(data.time) / float(model.opt.timestep))


def recording_summary(demos: list[Demonstration], seed: int | None = None) -> dict[str, Any]:
    """What the recording of ``demos`` cost, for ``PrimitiveLibrary.recording``."""
    per_demo = [int(d.physics_steps) for d in demos]
    summary: dict[str, Any] = {
        "demonstrations": len(demos),
        "physics_steps": sum(per_demo),
        "physics_steps_per_demonstration": per_demo,
        "sequences": [list(d.labels) for d in demos],
    }
    if seed is not None:
        summary["seed"] = seed
    return summary


def record_demonstration(
    scene: Scene,
    sequence: tuple[str, ...] | SequenceChooser,
    rng: np.random.Generator,
    context: ContextFunction | None = None,
) -> tuple[Demonstration, bool]:
    """Reset ``scene`` and demonstrate ``sequence`` in physics.

    Args:
        sequence: the primitives, or a chooser ``(scene, rng) -> primitives`` called after the
            reset (a task whose situation decides what is valid).
        context: if given, each primitive's context is read with it just before the primitive
            starts, and kept in ``Demonstration.contexts``.

    Returns:
        The recording and whether the task succeeded in physics.
    """
    scene.reset(rng)
    if callable(sequence):
        sequence = tuple(sequence(scene, rng))
    demonstrator = ScriptedDemonstrator(scene, rng)
    parts = [scene.robot_state()[None]]
    boundaries = [0]
    contexts = []
    for name in sequence:
        if context is not None:
            contexts.append(context(scene, name))
        states = demonstrator.demonstrate(name)
        parts.append(states[1:])
        boundaries.append(boundaries[-1] + len(states) - 1)
    demo = Demonstration(
        tuple(sequence),
        np.concatenate(parts),
        np.array(boundaries),
        scene.control_dt,
        None if context is None else tuple(contexts),
        physics_steps_since_reset(scene.model, scene.data),
    )
    warnings = sum(w.number for w in scene.data.warning)
    return demo, bool(scene.is_success()) and warnings == 0


def record_demonstrations(
    task: str,
    n_demos: int,
    seed: int,
    progress: Callable[[int, int, tuple[str, ...]], None] | None = None,
    max_attempts_per_demo: int = 5,
    *,
    object_jitter_m: float | None = 0.01,
    context: ContextFunction | None = None,
) -> list[Demonstration]:
    """Record ``n_demos`` successful demonstrations of ``task``: cycling through its
    demonstrated sequences (``TaskSpec.demonstrations``), or, for a task with a
    ``demonstration_chooser``, one sequence valid in each reset's situation.

    A demonstration that fails in physics (a slipped grasp) is discarded and redone with fresh
    noise, as a teacher would redo it. ``object_jitter_m`` is the scene's reset jitter (None:
    the scene's own default, e.g. the wider randomisation of a ``-v1`` task);
    ``context`` records each primitive's context (see :func:`record_demonstration`).

    Raises:
        EnvError: unknown task, bad ``n_demos`` or ``seed``, or a demonstration keeps failing.
    """
    spec = get_task(task)
    if n_demos < 1:
        raise EnvError(f"the number of demonstrations must be at least 1, got {n_demos}")
    if seed < 0:
        raise EnvError(f"the seed must be a non-negative integer, got {seed}")
    rng = np.random.default_rng(seed)
    jitter = {} if object_jitter_m is None else {"object_jitter_m": object_jitter_m}
    scene = make_scene(task, **jitter)
    plans: list[tuple[str, ...] | SequenceChooser]
    if spec.demonstration_chooser:
        plans = [load_entry_point(spec.demonstration_chooser)] * n_demos
    else:
        plans = list(spec.demonstration_sequences(n_demos))
    demos = []
    for i, plan in enumerate(plans):
        spent = 0  # the physics of discarded attempts is charged to the kept demonstration
        for _ in range(max_attempts_per_demo):
            demo, success = record_demonstration(scene, plan, rng, context)
            spent += demo.physics_steps
            if success:
                break
        else:
            raise EnvError(f"{task}: demonstration {i} failed {max_attempts_per_demo} times")
        demos.append(replace(demo, physics_steps=spent))
        if progress is not None:
            progress(i + 1, n_demos, demo.labels)
    return demos


#: ``PrimitiveLibrary.fit`` options for recorded demonstrations. ``cov_reg``: a weight-covariance
#: regulariser of 1e-4 (0.01 rad std per weight) instead of the package's 1e-8. With a few dozen
#: demonstrations of 140 weights, the sample covariance is rank deficient and full of spurious
#: start-goal correlations; conditioning on the start state then moves the goal by centimetres
#: and the replays fail (the README's "Primitives" gives the replays measured). The
#: regulariser keeps the correction of a start offset local to the beginning of the motion.
FIT_OPTIONS: dict[str, Any] = {"cov_reg": 1e-4}


def fit_library(demos: list[Demonstration], **fit_options: Any) -> PrimitiveLibrary:
    """Learn the primitive library (ProMPs, start/end states) from labelled segments.

    Args:
        demos: recorded demonstrations.
        fit_options: ``PrimitiveLibrary.fit`` keyword options overriding :data:`FIT_OPTIONS`.
    """
    fit_options = {**FIT_OPTIONS, **fit_options}
    segments: dict[str, list[Segment]] = {}
    for demo in demos:
        for label, segment in demo.segments():
            segments.setdefault(label, []).append(segment)
    return PrimitiveLibrary.fit(segments, **fit_options)


def save_trajectories(path: str | Path, task: str, demos: list[Demonstration]) -> None:
    """Write the recordings to one ``.npz`` (no pickle; a JSON header holds labels and format).

    Recorded contexts are kept as optional arrays ``context_{demo}_{primitive}`` (readers that
    do not know them ignore them; the format version is unchanged).
    """
    header = {
        "format": "mpgrammar.demonstrations",
        "version": _FILE_VERSION,
        "task": task,
        "control_dt": demos[0].control_dt,
        "labels": [list(d.labels) for d in demos],
        "state": "q1..q7 (rad), commanded gripper opening (m)",
    }
    arrays: dict[str, Any] = {"header": np.array(json.dumps(header))}
    for i, demo in enumerate(demos):
        arrays[f"states_{i}"] = demo.states
        arrays[f"boundaries_{i}"] = demo.boundaries
        if demo.contexts is not None:
            arrays[f"contexts_recorded_{i}"] = np.array(True)
            for j, context in enumerate(demo.contexts):
                if context is not None:
                    arrays[f"context_{i}_{j}"] = context
    with atomic_write(path, EnvError, "demonstrations", binary=True) as handle:
        np.savez_compressed(handle, **arrays)


def load_trajectories(path: str | Path) -> tuple[str, list[Demonstration]]:
    """Read a file of :func:`save_trajectories`: the task and its demonstrations.

    Raises:
        EnvError: the file is missing, truncated, or not a demonstrations file of this version.
    """
    try:
        check_npz_members(Path(path), "demonstrations")  # sizes and dtypes before any array
        with np.load(path, allow_pickle=False) as data:
            header = parse_json(str(data["header"]), f"{path}: header", EnvError)
            if header.get("format") != "mpgrammar.demonstrations":
                raise EnvError(f"{path}: not a demonstrations file")
            if header.get("version") != _FILE_VERSION:
                raise EnvError(f"{path}: demonstrations file version {header.get('version')}")
            demos = [
                Demonstration(
                    tuple(labels),
                    data[f"states_{i}"],
                    data[f"boundaries_{i}"],
                    float(header["control_dt"]),
                    _saved_contexts(data, i, len(labels)),
                )
                for i, labels in enumerate(header["labels"])
            ]
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as error:
        if isinstance(error, MPGrammarError):
            raise
        raise EnvError(f"{path}: cannot read demonstrations ({error})") from None
    return header["task"], demos


def _saved_contexts(
    data: Any, index: int, n_primitives: int
) -> tuple[NDArray[np.float64] | None, ...] | None:
    """The contexts :func:`save_trajectories` kept for demonstration ``index``, if any."""
    if f"contexts_recorded_{index}" not in data.files:
        return None
    keys = [f"context_{index}_{j}" for j in range(n_primitives)]
    return tuple(data[key] if key in data.files else None for key in keys)


@dataclass(frozen=True)
class DemosOutput:
    """Files written by :func:`record_and_learn`."""

    demos_path: Path
    trajectories_path: Path
    library_path: Path
    follow_path: Path
    library: PrimitiveLibrary


def record_and_learn(
    task: str,
    n_demos: int,
    seed: int,
    out_dir: str | Path,
    progress: Callable[[int, int, tuple[str, ...]], None] | None = None,
) -> DemosOutput:
    """Record ``n_demos`` demonstrations of ``task``, save them and the learned library.

    Writes ``<out_dir>/<task>.demos`` (DEMOS text format: one demonstration per line),
    ``<task>_trajectories.npz`` (:func:`save_trajectories`), ``<task>_library.npz``
    (``PrimitiveLibrary.save``) and ``<task>.follow`` (its follow relation, the
    ``mpgrammar induce --follow`` format).

    Raises:
        EnvError: bad task or count, or a demonstration keeps failing in physics.
        OSError: ``out_dir`` cannot be written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)  # before recording: a bad --out fails at once
    demos = record_demonstrations(task, n_demos, seed, progress)
    comment = f"{n_demos} scripted {task} demonstrations in MuJoCo (seed {seed})"
    return save_and_learn(task, demos, comment, out, seed=seed)


def save_and_learn(
    task: str,
    demos: list[Demonstration],
    comment: str,
    out: Path,
    *,
    context_names: dict[str, tuple[str, ...]] | None = None,
    seed: int | None = None,
) -> DemosOutput:
    """Write the files of :func:`record_and_learn` for recorded ``demos`` into ``out``.

    The library's ``recording`` holds :func:`recording_summary` of ``demos``.

    Args:
        task: the task's name, the files' prefix.
        demos: the recorded demonstrations.
        comment: the DEMOS file's comment line (without the ``# ``).
        out: an existing directory.
        context_names: for a contextual library (demonstrations recorded with contexts), the
            context entries of each contextual primitive (``envs.contexts.context_names``).
        seed: the recording's seed, kept in the summary.
    """
    demos_path = out / f"{task}.demos"
    write_demos(demos_path, (d.labels for d in demos), comment)
    trajectories_path = out / f"{task}_trajectories.npz"
    save_trajectories(trajectories_path, task, demos)
    library = replace(
        fit_library(demos, context_names=context_names),
        recording=recording_summary(demos, seed),
    )
    library_path = out / f"{task}_library.npz"
    library.save(library_path)
    follow_path = out / f"{task}.follow"
    write_text_file(follow_path, library.follow_relation_text(), "follow relation")
    return DemosOutput(demos_path, trajectories_path, library_path, follow_path, library)
