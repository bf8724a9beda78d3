"""Benchmark: executing one primitive in physics against raw ``mujoco.mj_step``.

For every primitive of each task's demonstrated sequences, from the same saved start state and in
the same run (interleaved, so machine load affects both alike):

- *execute*: ``envs.executor.execute_primitive`` — ProMP conditioning on the current state, the
  control rows at 50 Hz, ``mj_step(nstep=5)`` per row, and the scene's task hook;
- *raw (same physics)*: ``mujoco.rollout.rollout`` (MuJoCo's C loop of ``mj_step``) of exactly
  the same per-step actuator targets from the same start state and warm start: the identical
  N physics steps with no Python between them. execute / raw is the executor's overhead.
- *raw (held targets)*: one ``mujoco.mj_step(model, data, nstep=N)`` call from the same start
  state with the primitive's final targets held: the same number of steps of a simpler motion
  (the arm settles early, so the solver needs fewer iterations; reported for reference).

Usage: ``mpgrammar bench primitives`` or
``python -m experiments.benchmarks.primitives [--repeats R]``.
"""

from __future__ import annotations

import argparse
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout

from envs.contexts import primitive_context
from envs.executor import execute_primitive, plan_primitive
from envs.registry import get_task, make_scene, tasks
from envs.scenes import CONTROL_STEPS
from primitives.library import PrimitiveLibrary


def measure(task: str, repeats: int = 3, seed: int = 0) -> dict[str, float]:
    """Timings of ``task``'s demonstrated sequences, ``repeats`` times each.

    Returns:
        primitives, physics_steps_per_primitive, execute_s, raw_s, ratio, primitives_per_s,
        raw_us_per_step.
    """
    spec = get_task(task)
    library = PrimitiveLibrary.load(spec.library_path)
    scene = make_scene(task)
    model, data = scene.model, scene.data
    state_spec = mujoco.mjtState.mjSTATE_INTEGRATION
    saved = np.empty(mujoco.mj_stateSize(model, state_spec))
    execute_s = raw_s = held_s = 0.0
    full_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    full_state = np.empty(mujoco.mj_stateSize(model, full_spec))
    n_primitives = n_steps = 0
    rng = np.random.default_rng(seed)
    for _ in range(repeats):
        for sequence in spec.demonstrations:
            scene.reset(rng)
            for name in sequence:
                primitive = library[name]
                context = primitive_context(scene, primitive)  # None for a v0 library
                mujoco.mj_getState(model, data, saved, state_spec)
                controls = plan_primitive(scene, primitive, context)
                steps = len(controls) * CONTROL_STEPS
                per_step = np.repeat(controls, CONTROL_STEPS, axis=0)[None]
                mujoco.mj_getState(model, data, full_state, full_spec)
                warmstart = data.qacc_warmstart.copy()[None]
                output = np.empty((1, steps, full_state.size))
                start = time.perf_counter()
                rollout.rollout(
                    [model],
                    [data],
                    full_state[None],
                    per_step,
                    nstep=steps,
                    initial_warmstart=warmstart,
                    state=output,
                )
                raw_s += time.perf_counter() - start
                mujoco.mj_setState(model, data, saved, state_spec)
                data.ctrl[:] = controls[-1]
                start = time.perf_counter()
                mujoco.mj_step(model, data, nstep=steps)
                held_s += time.perf_counter() - start
                mujoco.mj_setState(model, data, saved, state_spec)
                start = time.perf_counter()
                result = execute_primitive(scene, primitive, context)
                execute_s += time.perf_counter() - start
                n_primitives += 1
                n_steps += result.physics_steps
    return {
        "primitives": n_primitives,
        "physics_steps_per_primitive": n_steps / n_primitives,
        "execute_s": execute_s,
        "raw_s": raw_s,
        "ratio": execute_s / raw_s,
        "primitives_per_s": n_primitives / execute_s,
        "raw_us_per_step": 1e6 * raw_s / n_steps,
        "held_us_per_step": 1e6 * held_s / n_steps,
        "ratio_held": execute_s / held_s,
        "execute_us_per_step": 1e6 * execute_s / n_steps,
    }


def format_table(rows: dict[str, dict[str, float]]) -> str:
    """A Markdown table of :func:`measure` results, one row per task."""
    lines = [
        "| task | primitives | physics steps / primitive | raw µs/step (same physics) | "
        "execute µs/step | execute / raw | raw µs/step (held targets) | execute / held | "
        "primitives / s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for task, r in rows.items():
        lines.append(
            f"| {task} | {r['primitives']:.0f} | {r['physics_steps_per_primitive']:.0f} | "
            f"{r['raw_us_per_step']:.1f} | {r['execute_us_per_step']:.1f} | "
            f"{r['ratio']:.3f} | {r['held_us_per_step']:.1f} | {r['ratio_held']:.3f} | "
            f"{r['primitives_per_s']:.0f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print the table; ``argv`` are this benchmark's own options (none when run from the CLI)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args([] if argv is None else argv)
    names = [
        name for name, spec in tasks().items() if spec.scene_entry_point and spec.demonstrations
    ]
    rows = {task: measure(task, args.repeats) for task in names}
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
