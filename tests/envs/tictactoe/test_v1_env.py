"""``MPGrammar/TicTacToeTurn-v1``: the situations it resets to, its mask, its scene fixes and
its episodes in physics."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.registry import get_task, make_scene
from envs.tictactoe.logic import CELLS, PRIMITIVES_V1, SOURCES, turn, valid_turns_v1
from envs.tictactoe.scene import BOARD_STONES, BOARD_TOP_M, ROBOT_STONES, STONE_HALF_HEIGHT_M

ENV_ID = "MPGrammar/TicTacToeTurn-v1"


@pytest.fixture(scope="module")
def env() -> gym.Env:
    made = gym.make(ENV_ID)
    yield made
    made.close()


def test_resets_draw_the_documented_situations(env: gym.Env) -> None:
    base = env.unwrapped
    scene = base.scene
    stocked_kinds, taken_counts = set(), set()
    for seed in range(150):
        env.reset(seed=seed)
        stocked, taken = scene.stocked_at_reset, scene.taken_at_reset
        stocked_kinds.add(stocked)
        taken_counts.add(len(taken))
        assert stocked and len(taken) <= 6
        for stone, source in zip(ROBOT_STONES, SOURCES, strict=True):
            offset = scene.body_position(stone)[:2] - scene.site_position(source)[:2]
            if source in stocked:
                assert np.max(np.abs(offset)) <= 0.05
                assert scene.stone_at_source(source) == stone
            else:
                assert scene.stone_at_source(source) is None
        for stone, cell in zip(BOARD_STONES, taken, strict=False):
            assert scene.stone_cell(stone) == cell
        assert [c for c in CELLS if scene.cell_taken(c)] == list(taken)
        mask = dict(zip(base.primitive_names, base.action_masks(), strict=True))
        assert {s for s in SOURCES if mask[f"pick_{s}"]} == set(stocked)
        assert not any(mask[f"place_{c}"] for c in CELLS) and not mask["open"]
        assert mask["close"] and mask["home"]
    assert stocked_kinds == {("near",), ("far",), ("near", "far")}
    assert taken_counts == set(range(7))


def test_language_and_layout(env: gym.Env) -> None:
    base = env.unwrapped
    assert base.valid_sequences() == valid_turns_v1() == get_task("tictactoe-v1").language
    assert len(base.valid_sequences()) == 18
    assert base.primitive_names == PRIMITIVES_V1
    obs, _ = env.reset(seed=0)
    assert obs.shape == (100,) and env.observation_space.contains(obs)


def _fall(scene_task: str, xy: tuple[float, float], height_m: float, steps: int) -> np.ndarray:
    """Drop stone_near from ``height_m`` at ``xy``; its height at every physics step."""
    scene = make_scene(scene_task)
    scene.reset(np.random.default_rng(0))
    scene.place_free_body("stone_near", np.array([*xy, height_m]))
    mujoco.mj_forward(scene.model, scene.data)
    heights = []
    for _ in range(steps):
        mujoco.mj_step(scene.model, scene.data)
        heights.append(scene.body_position("stone_near")[2])
    return np.array(heights)


def test_a_stone_dropped_from_home_height_does_not_sink_into_the_board() -> None:
    flat = BOARD_TOP_M + STONE_HALF_HEIGHT_M
    v1 = _fall("tictactoe-v1", (0.5, 0.0), 0.35, 400)
    v0 = _fall("tictactoe", (0.5, 0.0), 0.35, 400)
    # Measured: v1 4.5 mm for one 4 ms step at the 2.6 m/s of impact, v0 (unchanged) 14 mm,
    # through its 8 mm board into the table.
    assert flat - v1.min() < 0.006
    assert abs(v1[-1] - flat) < 0.002
    assert flat - v0.min() > 0.01


def test_a_stone_off_the_table_lands_on_the_collision_floor() -> None:
    heights = _fall("tictactoe-v1", (1.4, 0.0), 0.05, 800)
    assert abs(heights[-1] - (-0.75 + STONE_HALF_HEIGHT_M)) < 0.005


@pytest.mark.slow
def test_valid_turns_succeed_and_the_mask_follows_the_stones(env: gym.Env) -> None:
    base = env.unwrapped
    names = base.primitive_names
    for seed in range(4):
        env.reset(seed=100 + seed)
        scene = base.scene
        free = [c for c in CELLS if c not in scene.taken_at_reset]
        sequence = turn(scene.stocked_at_reset[-1], free[seed % len(free)])
        info: dict = {}
        for name in sequence:
            _, reward, terminated, _, info = env.step(names.index(name))
            assert info["feasible"], name
            mask = dict(zip(names, info["action_mask"], strict=True))
            if name == "close":  # holding: closed read from the fingers, taken cells masked
                assert base._gripper_closed() and mask["open"] and not mask["close"]
                assert {c for c in CELLS if mask[f"place_{c}"]} == set(free)
            if name == "open":
                assert not base._gripper_closed()
        assert terminated and reward == 1.0 and info["is_success"], info["reason"]


@pytest.mark.slow
@pytest.mark.parametrize("masked", [True, False])
def test_random_episodes_run_clean(env: gym.Env, masked: bool) -> None:
    rng = np.random.default_rng(7)
    for episode in range(4):
        _, info = env.reset(seed=episode)
        done = False
        while not done:
            choices = np.flatnonzero(info["action_mask"]) if masked else np.arange(14)
            obs, reward, terminated, truncated, info = env.step(int(rng.choice(choices)))
            assert np.isfinite(obs).all() and np.isfinite(reward)
            assert "sim_error" not in info, info["sim_error"]
            done = terminated or truncated
        positions = [env.unwrapped.scene.body_position(s) for s in env.unwrapped.scene.objects]
        assert all(p[2] > -0.8 for p in positions)
