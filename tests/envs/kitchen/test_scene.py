"""The kitchen wrapper: the tracking controller, the object kinematics, the hand's facts."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from envs.demonstrator import minimum_jerk
from envs.kitchen.demonstration import ObjectKinematics
from envs.kitchen.logic import HOME
from envs.kitchen.scene import KitchenScene


@pytest.fixture(scope="module")
def scene() -> KitchenScene:
    return KitchenScene()


@pytest.mark.slow
def test_controller_tracks_a_joint_reference_against_gravity(scene: KitchenScene) -> None:
    """Every joint moves 0.3 rad and back in 4 s; the measured joints stay within 8 mrad.

    Measured: 5 mrad. Without the gravity term the shoulder sags 20-30 mrad, without the lag
    compensation the joints trail by ~30 mrad at speed."""
    scene.reset(np.random.default_rng(0))
    start = scene.robot_state()
    # Stay inside the joint limits (the kitchen's reset posture touches joint 2's lower one).
    offset = np.array([0.3, 0.3, 0.3, -0.3, 0.3, 0.3, 0.3])
    out = minimum_jerk(start[:7], start[:7] + offset, 25)
    back = minimum_jerk(out[-1], start[:7], 25)
    reference = np.empty((51, 8))
    reference[0], reference[1:, 7] = start, start[7]
    reference[1:, :7] = np.vstack([out, back])
    states = np.empty((50, 8))
    physics_steps = scene.track(reference, states)
    assert physics_steps == 50 * 40
    error = np.abs(states[:, :7] - reference[1:, :7]).max()
    assert error < 0.008, error
    np.testing.assert_array_equal(states[:, 7], reference[1:, 7])


def test_object_kinematics_turns_sites_about_their_joint_axes(scene: KitchenScene) -> None:
    scene.reset(np.random.default_rng(0))
    model, data = scene.model, scene.data
    kinematics = ObjectKinematics(model)
    before = data.qpos.copy()
    for site, joint in [("microhandle_site", "microwave"), ("hinge_site2", "right_hinge_cabinet")]:
        j = model.joint(joint).id
        anchor, axis = data.xanchor[j].copy(), data.xaxis[j].copy()
        start = data.site_xpos[model.site(site).id].copy()
        now = data.qpos[model.joint(joint).qposadr[0]]
        for angle in (-0.7, 0.4, 1.2):
            position, rotation = kinematics.site_pose(data.qpos, site, joint, angle)
            turn = np.empty(9)
            quat = np.empty(4)
            mujoco.mju_axisAngle2Quat(quat, axis, angle - now)
            mujoco.mju_quat2Mat(turn, quat)
            expected = anchor + turn.reshape(3, 3) @ (start - anchor)
            np.testing.assert_allclose(position, expected, atol=1e-9)
            np.testing.assert_allclose(np.linalg.det(rotation), 1.0, atol=1e-9)
    # The scratch data is its own: the kitchen's state is untouched.
    np.testing.assert_array_equal(data.qpos, before)


def test_fresh_reset_facts(scene: KitchenScene) -> None:
    scene.reset(np.random.default_rng(0))
    hand = scene.hand()
    assert hand.place == HOME and not hand.gripper_closed
    assert scene.completed() == ()
    np.testing.assert_allclose(scene.hand_position(), scene.home_hand_position(), atol=0.01)
    np.testing.assert_allclose(scene.robot_state()[:7], scene.home_qpos, atol=0.01)


def test_the_indexed_observation_is_the_kitchens_own(scene: KitchenScene) -> None:
    # Same values and the same noise draws as FrankaRobot._get_obs, at a moved state.
    scene.reset(np.random.default_rng(3))
    robot = scene.robot
    scene.data.qpos[:9] += np.linspace(0.01, 0.09, 9)
    scene.data.qvel[:9] = np.linspace(-0.5, 0.5, 9)
    state = robot.np_random.bit_generator.state
    ours = robot._get_obs()
    ours_last = robot._last_robot_qpos.copy()
    after_ours = robot.np_random.bit_generator.state
    robot.np_random.bit_generator.state = state
    theirs = type(robot)._get_obs(robot)
    np.testing.assert_array_equal(ours, theirs)
    np.testing.assert_array_equal(ours_last, robot._last_robot_qpos)
    assert robot.np_random.bit_generator.state == after_ours
    assert not np.array_equal(ours[:9], scene.data.qpos[:9])  # the noise is there


@pytest.mark.slow
def test_a_subtask_does_the_same_physics_with_either_observation() -> None:
    # The indexed observation changes no bit of an episode: same controls, same noise draws.
    from envs.kitchen.demonstration import KitchenDemonstrator
    from envs.kitchen.logic import task_sequence

    finals = []
    for own in (True, False):
        scene = KitchenScene()
        if own:
            del scene.robot._get_obs
        scene.reset(np.random.default_rng(0))
        demonstrator = KitchenDemonstrator(scene, np.random.default_rng(1))
        for name in task_sequence(("light switch",)):
            demonstrator.demonstrate(name)
        finals.append((scene.data.qpos.copy(), scene.completed()))
    np.testing.assert_array_equal(finals[0][0], finals[1][0])
    assert finals[0][1] == finals[1][1] == ("light switch",)
