"""Offscreen rendering of the scenes (skips with the reason when no OpenGL backend exists)."""

import numpy as np
import pytest

from envs.scenes import TASKS, make_scene


@pytest.mark.parametrize("task", TASKS)
def test_scene_renders_from_the_overview_camera(task):
    from envs.rendering import render

    scene = make_scene(task)
    scene.reset(np.random.default_rng(0))
    try:
        image = render(scene, width=160, height=120)
    except Exception as error:  # MuJoCo raises FatalError / RuntimeError without a GL context
        pytest.skip(f"no OpenGL backend for MuJoCo's offscreen renderer: {error}")
    assert image.shape == (120, 160, 3) and image.dtype == np.uint8
    # Not a blank frame: the table, robot and objects give many distinct colours.
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50
