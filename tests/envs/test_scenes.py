"""The MuJoCo scenes compile, hold still at home, and survive random control without warnings."""

import mujoco
import numpy as np
import pytest

from envs.errors import EnvError
from envs.registry import get_task, load_entry_point, make_scene
from envs.scenes import CONTROL_STEPS, HOME_QPOS, load_model

TASKS = ("tictactoe", "toolbox")


def _mjcf(task: str):
    return load_entry_point(get_task(task).scene_entry_point).mjcf


@pytest.mark.parametrize("task", TASKS)
def test_scene_steps_two_seconds_of_random_control_without_warnings(task):
    scene = make_scene(task)
    scene.reset(np.random.default_rng(0))
    model, data = scene.model, scene.data
    rng = np.random.default_rng(1)
    low, high = model.actuator_ctrlrange.T
    for _ in range(round(2.0 / (CONTROL_STEPS * model.opt.timestep))):
        data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data, nstep=CONTROL_STEPS)
    assert data.time == pytest.approx(2.0)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()


@pytest.mark.parametrize("task", TASKS)
def test_home_keyframe_is_a_resting_state(task):
    scene = make_scene(task)
    scene.reset(np.random.default_rng(0))
    before = scene.data.qpos.copy()
    mujoco.mj_step(scene.model, scene.data, nstep=250)  # 1 s with the ctrl of the keyframe
    np.testing.assert_allclose(scene.robot_state()[:7], HOME_QPOS, atol=2e-3)
    assert scene.robot_state()[7] == pytest.approx(0.08)
    # Objects rest where reset put them (within 2 mm).
    np.testing.assert_allclose(scene.data.qpos[9:], before[9:], atol=2e-3)


def test_reset_is_deterministic_given_the_generator():
    first, second = make_scene("toolbox"), make_scene("toolbox")
    first.reset(np.random.default_rng(7))
    second.reset(np.random.default_rng(7))
    np.testing.assert_array_equal(first.data.qpos, second.data.qpos)
    second.reset(np.random.default_rng(8))
    assert not np.array_equal(first.data.qpos, second.data.qpos)


def test_load_model_returns_independent_copies():
    first, second = load_model(_mjcf("tictactoe")), load_model(_mjcf("tictactoe"))
    first.opt.timestep = 0.01
    assert second.opt.timestep == pytest.approx(0.004)


def test_unknown_task_is_a_clear_error():
    with pytest.raises(EnvError, match="unknown task 'chess'"):
        make_scene("chess")


@pytest.mark.parametrize("task", TASKS)
def test_grasping_has_no_weld_assist(task):
    # Grasps hold by contact and friction only (envs/scenes.py): no equality constraints at all.
    assert load_model(_mjcf(task)).neq == 0
