"""Offscreen rendering of the scenes (skips with the reason when no OpenGL backend exists)."""

import mujoco
import numpy as np
import pytest

from envs.registry import make_scene
from envs.rendering import opengl_unavailable_reason, render

TASKS = ("tictactoe", "toolbox")


@pytest.fixture(scope="module")
def opengl() -> None:
    # Probed in a child process: MuJoCo without a backend may abort instead of raising. Any
    # other rendering error below (a bad camera, a blank frame) fails the test.
    reason = opengl_unavailable_reason()
    if reason is not None:
        pytest.skip(f"no OpenGL backend for MuJoCo's offscreen renderer: {reason}")


@pytest.mark.parametrize("task", TASKS)
def test_scene_renders_from_the_overview_camera(task, opengl):
    scene = make_scene(task)
    scene.reset(np.random.default_rng(0))
    image = render(scene, width=160, height=120)
    assert image.shape == (120, 160, 3) and image.dtype == np.uint8
    # Not a blank frame: the table, robot and objects give many distinct colours.
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50


def test_the_objects_are_drawn(opengl):
    # The task's collision geoms must not sit in a group the renderer hides: moving the stones
    # out of view changes the picture.
    scene = make_scene("tictactoe")
    scene.reset(np.random.default_rng(0))
    with mujoco.Renderer(scene.model, 120, 160) as renderer:
        renderer.update_scene(scene.data, camera="overview")
        before = renderer.render().copy()
        for stone in scene.objects:
            scene.place_free_body(stone, np.array([5.0, 5.0, -5.0]))
        mujoco.mj_forward(scene.model, scene.data)
        renderer.update_scene(scene.data, camera="overview")
        after = renderer.render()
    # Each stone covers ~12 pixels of this 160 x 120 frame (measured: 28 change in all).
    assert np.abs(before.astype(int) - after).sum(axis=2).astype(bool).sum() > 10


def test_unavailable_backend_gives_a_reason(monkeypatch):
    # An invalid MUJOCO_GL makes MuJoCo's import fail in the probe: reported, not raised.
    opengl_unavailable_reason.cache_clear()
    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")
    try:
        reason = opengl_unavailable_reason()
    finally:
        opengl_unavailable_reason.cache_clear()
    assert reason is not None and reason.startswith("MUJOCO_GL=no-such-backend")
