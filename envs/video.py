"""Saving an episode as a GIF or MP4 (imageio).

Usage::

    env = gym.make("MPGrammar/TicTacToeTurn-v0", render_mode="rgb_array")
    frames = record_episode(env, ["pick_near", "close", "place_left", "open", "home"], seed=0)
    save_video(frames, "turn.gif", fps=4)

``record_episode`` renders one frame after reset and ``frames_per_primitive`` frames per
primitive (the last one at its end, the others replayed from its recorded physics states), so a
GIF shows the motion without one image per physics step.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError


def save_video(frames: Sequence[NDArray[np.uint8]], path: str | Path, fps: float = 8.0) -> Path:
    """Write frames to ``path``: a GIF for ``.gif`` (looping), an MP4 for ``.mp4``.

    Args:
        frames: (height, width, 3) uint8 images, all the same size.
        path: output file; its suffix chooses the format. MP4 goes through the
            ``imageio-ffmpeg`` package (a dependency); imageio resizes an odd frame side to
            the next even one.
        fps: frames per second.

    Returns:
        The path written.

    Raises:
        EnvError: no frames, or a suffix other than ``.gif`` / ``.mp4``.
    """
    import imageio.v3 as iio

    path = Path(path)
    if not frames:
        raise EnvError(f"{path}: no frames to save")
    suffix = path.suffix.lower()
    if suffix == ".gif":
        iio.imwrite(path, np.stack(frames), extension=".gif", duration=1000.0 / fps, loop=0)
    elif suffix == ".mp4":
        # H.264 in yuv420p needs even sides only; imageio's default (16) would resize 240x180.
        iio.imwrite(path, np.stack(frames), extension=".mp4", fps=fps, macro_block_size=2)
    else:
        raise EnvError(f"{path}: unknown video format {suffix!r} (use .gif or .mp4)")
    return path


def record_episode(
    env: Any,
    primitives: Sequence[str | int],
    seed: int | None = None,
    frames_per_primitive: int = 4,
) -> list[NDArray[np.uint8]]:
    """Run ``primitives`` from ``reset(seed=seed)`` and render the episode.

    Args:
        env: a ``PrimitiveEnv`` (or a wrapper of one) made with ``render_mode="rgb_array"``.
        primitives: primitive names or action indices, executed until the episode ends.
        seed: the reset seed.
        frames_per_primitive: frames rendered during each primitive (evenly spaced in time).

    Returns:
        The frames, (height, width, 3) uint8 each.

    Raises:
        EnvError: the env renders nothing, or a primitive name is unknown.
    """
    base = env.unwrapped
    names = list(base.primitive_names)
    env.reset(seed=seed)
    first = env.render()
    if first is None:
        raise EnvError("record_episode: the env was made without render_mode='rgb_array'")
    frames = [first]
    for primitive in primitives:
        if isinstance(primitive, str):
            if primitive not in names:
                raise EnvError(f"record_episode: unknown primitive {primitive!r}")
            primitive = names.index(primitive)
        snapshots = _PhysicsSnapshots(base, frames_per_primitive)
        with snapshots:
            _, _, terminated, truncated, _ = env.step(primitive)
        frames.extend(snapshots.render(base))
        frames.append(env.render())
        if terminated or truncated:
            break
    return frames


class _PhysicsSnapshots:
    """Records the physics state every few ``mj_step`` calls during one env step.

    It wraps ``mujoco.mj_step`` for the duration of the ``with`` block, which leaves the
    simulation untouched (only copies of the state are kept).
    """

    def __init__(self, base: Any, n_frames: int) -> None:
        self.base = base
        self.n_frames = n_frames
        self.states: list[NDArray[np.float64]] = []
        self._spec = mujoco.mjtState.mjSTATE_INTEGRATION

    def __enter__(self) -> _PhysicsSnapshots:
        model = self.base.model
        self._original = mujoco.mj_step
        size = mujoco.mj_stateSize(model, self._spec)
        original, states, spec = self._original, self.states, self._spec

        def stepping(m: Any, d: Any, nstep: int = 1) -> None:
            original(m, d, nstep=nstep)
            state = np.empty(size)
            mujoco.mj_getState(m, d, state, spec)
            states.append(state)

        mujoco.mj_step = stepping
        return self

    def __exit__(self, *exc: object) -> None:
        mujoco.mj_step = self._original

    def render(self, base: Any) -> list[NDArray[np.uint8]]:
        """Frames at ``n_frames - 1`` evenly spaced recorded states (the end is rendered after)."""
        if len(self.states) < 2 or self.n_frames < 2:
            return []
        model, data = base.model, base.data
        current = np.empty(mujoco.mj_stateSize(model, self._spec))
        mujoco.mj_getState(model, data, current, self._spec)
        picks = np.linspace(0, len(self.states) - 1, self.n_frames + 1)[1:-1].round().astype(int)
        frames = []
        for index in picks:
            mujoco.mj_setState(model, data, self.states[index], self._spec)
            mujoco.mj_forward(model, data)
            frames.append(base.render())
        mujoco.mj_setState(model, data, current, self._spec)
        mujoco.mj_forward(model, data)
        return frames


def save_episode_video(
    env_id: str,
    primitives: Sequence[str],
    path: str | Path,
    seed: int = 0,
    width: int = 240,
    height: int = 180,
    frames_per_primitive: int = 3,
    fps: float = 6.0,
    camera: str = "closeup",
) -> Path:
    """Make ``env_id`` with ``render_mode="rgb_array"``, run ``primitives`` and save the video.

    The README's GIFs were made with (``MUJOCO_GL=osmesa`` on a headless machine)::

        python -c "from envs.video import save_episode_video as s; from envs.registry import \\
            get_task as t; \\
            s('MPGrammar/TicTacToeTurn-v0', t('tictactoe').demonstrations[3], \\
              'docs/tictactoe_turn.gif'); \\
            s('MPGrammar/ToolboxAssembly-v0', t('toolbox').demonstrations[0], \\
              'docs/toolbox_assembly.gif', frames_per_primitive=1, fps=8)"
    """
    import gymnasium as gym

    env = gym.make(env_id, render_mode="rgb_array", width=width, height=height, camera=camera)
    try:
        frames = record_episode(env, primitives, seed, frames_per_primitive)
    finally:
        env.close()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return save_video(frames, path, fps)
