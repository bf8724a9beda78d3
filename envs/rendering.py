"""Offscreen pictures of the scenes (headless: ``MUJOCO_GL=osmesa`` with Debian's libosmesa6).

The README's pictures were made with::

    MUJOCO_GL=osmesa python -c "from envs.rendering import save_scene_image as s; \\
        s('tictactoe', 'docs/tictactoe_scene.png'); s('toolbox', 'docs/toolbox_scene.png')"
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.registry import make_scene
from envs.scenes import Scene

# Renders one frame of an empty model (a bare GLContext "succeeds" under GLFW without a display).
_PROBE = (
    "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); "
    "r = mujoco.Renderer(m, 8, 8); r.update_scene(mujoco.MjData(m)); r.render(); r.close()"
)


@functools.cache
def opengl_unavailable_reason() -> str | None:
    """Why MuJoCo cannot render offscreen here (``MUJOCO_GL`` backend), or None if it can.

    The probe runs in a child process: without a usable backend MuJoCo does not always raise
    (GLFW without a display aborts the whole process on the second attempt).

    Returns:
        None, or one line naming the backend and MuJoCo's complaint.
    """
    backend = os.environ.get("MUJOCO_GL", "glfw (default)")
    try:
        probe = subprocess.run(
            [sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=120
        )
    except subprocess.TimeoutExpired:
        return f"MUJOCO_GL={backend}: creating an OpenGL context timed out"
    if probe.returncode == 0:
        return None
    lines = [line for line in probe.stderr.splitlines() if line.strip()]
    detail = lines[-1] if lines else f"exit status {probe.returncode}"
    return f"MUJOCO_GL={backend}: no OpenGL context ({detail})"


def render(scene: Scene, width: int = 960, height: int = 720, camera: str = "overview") -> NDArray:
    """(height, width, 3) uint8 RGB image of the scene's current state from ``camera``.

    Raises:
        mujoco.FatalError / RuntimeError: no OpenGL backend (see
            :func:`opengl_unavailable_reason`), or an unknown camera (ValueError).
    """
    with mujoco.Renderer(scene.model, height, width) as renderer:
        renderer.update_scene(scene.data, camera=camera)
        return renderer.render().copy()


def save_scene_image(task: str, path: str | Path, seed: int = 0) -> Path:
    """Render the reset scene of ``task`` to a PNG file ``path``."""
    import imageio.v3 as iio

    scene = make_scene(task)
    scene.reset(np.random.default_rng(seed))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, render(scene))
    return path
