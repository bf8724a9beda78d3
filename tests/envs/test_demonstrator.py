"""IK, the scripted demonstrator and the executor, checked in physics."""

import mujoco
import numpy as np
import pytest

from envs.demonstrator import GRASP_HEIGHT_M, ScriptedDemonstrator, minimum_jerk
from envs.executor import CONTROL_STEPS, PrimitiveExecutor, plan_primitive
from envs.ik import HAND_DOWN, DampedLeastSquaresIK
from envs.registry import get_task, make_scene
from envs.scenes import HAND_SITE, HOME_QPOS
from envs.tictactoe.scene import STONE_HALF_HEIGHT_M
from primitives.library import PrimitiveLibrary


@pytest.mark.parametrize("target", [(0.35, -0.32, 0.055), (0.5, 0.09, 0.2), (0.68, 0.0, 0.07)])
def test_ik_solution_puts_the_site_at_the_target_under_full_forward_kinematics(target):
    scene = make_scene("tictactoe")
    ik = DampedLeastSquaresIK(scene.model, HAND_SITE, scene.arm_dof_adr, HOME_QPOS)
    result = ik.solve(np.array(target), HAND_DOWN, HOME_QPOS)
    assert result.converged
    data = mujoco.MjData(scene.model)  # independent oracle: mj_forward on fresh data
    data.qpos[scene.arm_qpos_adr] = result.qpos
    mujoco.mj_forward(scene.model, data)
    np.testing.assert_allclose(data.site_xpos[scene.hand_site], target, atol=1e-3)
    np.testing.assert_allclose(data.site_xmat[scene.hand_site].reshape(3, 3), HAND_DOWN, atol=1e-2)


def test_minimum_jerk_ends_at_the_target_with_zero_slope():
    path = minimum_jerk(np.zeros(2), np.ones(2), 50)
    np.testing.assert_allclose(path[-1], 1.0)
    assert np.all(np.diff(path[:, 0]) >= 0)
    assert path[-1, 0] - path[-2, 0] < 1e-3


def test_scripted_pick_and_close_grasp_the_stone_in_physics():
    scene = make_scene("tictactoe")
    scene.reset(np.random.default_rng(3))
    demo = ScriptedDemonstrator(scene, np.random.default_rng(4))
    stone = scene.body_position("stone_far")
    states = demo.demonstrate("pick_far")
    assert states.shape[1] == 8 and np.all(states[:, 7] == pytest.approx(0.08))
    expected = stone + [0, 0, GRASP_HEIGHT_M["stone"] - STONE_HALF_HEIGHT_M]
    np.testing.assert_allclose(scene.hand_position(), expected, atol=0.01)
    assert not scene.is_grasped("stone_far")
    demo.demonstrate("close")
    assert scene.is_grasped("stone_far")
    demo.demonstrate("place_left")
    assert scene.is_grasped("stone_far")  # carried, not dropped
    demo.demonstrate("open")
    assert scene.stone_cell("stone_far") == "left"


def test_executor_starts_at_the_current_state_and_counts_physics_steps(tictactoe_library):
    scene = make_scene("tictactoe")
    scene.reset(np.random.default_rng(0))
    controls = plan_primitive(scene, tictactoe_library["pick_near"])
    # Conditioned on the current state: the first target is one control period from home.
    assert np.max(np.abs(controls[0, :7] - HOME_QPOS)) < 0.02
    steps = PrimitiveExecutor(scene, tictactoe_library).execute("pick_near")
    assert steps == len(controls) * CONTROL_STEPS
    assert scene.data.time == pytest.approx(steps * scene.model.opt.timestep)
    end = tictactoe_library["pick_near"].end.mean
    np.testing.assert_allclose(scene.robot_state()[:7], end[:7], atol=0.03)


@pytest.fixture(scope="module")
def tictactoe_library():
    return PrimitiveLibrary.load(get_task("tictactoe").library_path)


def test_affine_plan_equals_direct_conditioning_from_an_off_demonstration_state(
    tictactoe_library, plan_primitive_exact
):
    scene = make_scene("tictactoe")
    scene.reset(np.random.default_rng(0))
    scene.data.qpos[scene.arm_qpos_adr] += np.random.default_rng(1).normal(0, 0.05, 7)
    scene.data.ctrl[7:] = 0.013
    for name in tictactoe_library.names:
        fast = plan_primitive(scene, tictactoe_library[name])
        exact = plan_primitive_exact(scene, tictactoe_library[name])
        np.testing.assert_allclose(fast, exact, atol=1e-9, err_msg=name)


def test_repeated_home_from_home_does_not_drift_away():
    # Off the demonstrations (home starts after `open`, not at home). Shipped toolbox library,
    # seed 0. Conditioning on the start alone: the planned end is 0.12 rad off home's learned end
    # and the hand ends 0.11, 0.15, 0.17 m from where it started over three `home`s. Also
    # conditioning on the demonstrated end distribution (measured): plan ends <= 0.053 rad off,
    # hand 0.066, 0.083, 0.088 m (converging). Tolerances: 0.07 rad, 0.1 m.
    library = PrimitiveLibrary.load(get_task("toolbox").library_path)
    scene = make_scene("toolbox")
    scene.reset(np.random.default_rng(0))
    start = scene.hand_position()
    executor = PrimitiveExecutor(scene, library)
    for _ in range(3):
        final_target = executor.plan("home")[-1, :7]
        assert np.abs(final_target - library["home"].end.mean[:7]).max() < 0.07
        executor.execute("home")
    assert sum(w.number for w in scene.data.warning) == 0
    assert np.linalg.norm(scene.hand_position() - start) < 0.1
