"""Recording ``ToolboxAssembly-v1``: random situations, a random valid assembly in each, with the
contexts of the primitives, and the contextual library learned from them.

``mpgrammar demos toolbox-v1 --n N --seed S --out DIR`` runs :func:`record_and_learn` (the
task's ``TaskSpec.recorder``); the files are those of ``envs.recording.record_and_learn``, the
library contextual (``take_board`` in ``board.x, board.y, board.yaw``, ``take_screw`` in
``screw.x, screw.y``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from envs.contexts import record_and_learn_contextual
from envs.recording import DemosOutput
from envs.toolbox.scene_v1 import V1_OBJECT_JITTER_M


def record_and_learn(
    task: str,
    n_demos: int,
    seed: int,
    out_dir: str | Path,
    progress: Callable[[int, int, tuple[str, ...]], None] | None = None,
) -> DemosOutput:
    """Record ``n_demos`` v1 demonstrations (situations and assemblies drawn from ``seed``),
    write the DEMOS file, the trajectories with their contexts, the contextual library and its
    follow relation into ``out_dir`` (``envs.contexts.record_and_learn_contextual`` with the
    v1 items' jitter, :data:`envs.toolbox.scene_v1.V1_OBJECT_JITTER_M`).

    Raises:
        EnvError: bad count or seed, or a demonstration keeps failing in physics.
        OSError: ``out_dir`` cannot be written.
    """
    return record_and_learn_contextual(
        task,
        n_demos,
        seed,
        out_dir,
        progress,
        object_jitter_m=V1_OBJECT_JITTER_M,
        situations="random situations and valid assemblies",
    )
