"""Offscreen pictures of the scenes (headless: ``MUJOCO_GL=osmesa`` with Debian's libosmesa6).

The README's pictures were made with::

    MUJOCO_GL=osmesa python -c "from envs.rendering import save_scene_image as s; \\
        s('tictactoe', 'docs/tictactoe_scene.png'); s('toolbox', 'docs/toolbox_scene.png')"
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.scenes import Scene, make_scene


def render(scene: Scene, width: int = 960, height: int = 720, camera: str = "overview") -> NDArray:
    """(height, width, 3) uint8 RGB image of the scene's current state from ``camera``.

    Raises:
        mujoco.FatalError / RuntimeError: no OpenGL backend (MuJoCo's message says which).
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
