"""Rendering and saving an episode (skips where MuJoCo finds no OpenGL backend)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.errors import EnvError
from envs.rendering import opengl_unavailable_reason
from envs.video import record_episode, save_video

TURN = ("pick_near", "close", "place_left", "open", "home")


@pytest.fixture
def rendering_env() -> gym.Env:
    # Probed in a child process: without a backend, GLFW aborts this process instead of raising.
    reason = opengl_unavailable_reason()
    if reason is not None:
        pytest.skip(reason)
    env = gym.make("MPGrammar/TicTacToeTurn-v0", render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    yield env
    env.close()


def test_render_shape_and_episode_gif(rendering_env: gym.Env, tmp_path: Path) -> None:
    import imageio.v3 as iio

    image = rendering_env.render()
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8 and image.std() > 0
    frames = record_episode(rendering_env, TURN, seed=0, frames_per_primitive=2)
    # One frame after reset, then per primitive one replayed mid-motion frame and its end.
    assert len(frames) == 1 + 2 * len(TURN)
    assert not np.array_equal(frames[0], frames[3])  # the arm moved
    path = save_video(frames, tmp_path / "turn.gif", fps=4)
    back = iio.imread(path)
    assert back.shape == (len(frames), 48, 64, 3)


def test_recording_leaves_the_episode_unchanged(rendering_env: gym.Env) -> None:
    record_episode(rendering_env, TURN[:2], seed=5, frames_per_primitive=3)
    recorded = rendering_env.unwrapped.data.qpos.copy()
    plain = gym.make("MPGrammar/TicTacToeTurn-v0")
    plain.reset(seed=5)
    for name in TURN[:2]:
        plain.step(plain.unwrapped.primitive_names.index(name))
    np.testing.assert_array_equal(plain.unwrapped.data.qpos, recorded)


def test_save_video_errors(tmp_path: Path) -> None:
    with pytest.raises(EnvError, match="no frames"):
        save_video([], tmp_path / "x.gif")
    with pytest.raises(EnvError, match="unknown video format"):
        save_video([np.zeros((4, 4, 3), np.uint8)], tmp_path / "x.avi")


@pytest.mark.parametrize("env_id", ["MPGrammar/TicTacToeTurn-v0", "MPGrammar/ToolboxAssembly-v0"])
def test_gymnasium_render_check(rendering_env: gym.Env, env_id: str) -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, render_mode="rgb_array", width=64, height=48)
    try:
        check_env(env.unwrapped)  # with its render check
    finally:
        env.close()


def test_mp4_round_trip(tmp_path: Path) -> None:
    """MP4 through imageio-ffmpeg (a dependency): the frames come back with their shape and,
    up to compression, their content (a bright square moving right)."""
    import imageio.v3 as iio

    frames = []
    for i in range(8):
        frame = np.zeros((50, 64, 3), np.uint8)  # 50: even, not a multiple of 16
        frame[16:32, 4 * i : 4 * i + 16] = 255
        frames.append(frame)
    path = save_video(frames, tmp_path / "moving.mp4", fps=4)
    back = iio.imread(path)
    assert back.shape == (8, 50, 64, 3)  # not resized
    columns = [int(np.argmax(f.mean(axis=2)[24] > 128)) for f in back]  # middle row
    assert columns == [4 * i for i in range(8)]
