"""The v1 toolbox scene: its randomisation, its person (released and at rest) and its fixes."""

import mujoco
import numpy as np
import pytest

from envs.contexts import scene_context
from envs.registry import make_scene
from envs.supply import half_turn_yaw
from envs.toolbox.scene import HANDOVER_CENTER, HANDOVER_TOP_M
from envs.toolbox.scene_v1 import V1_OBJECT_JITTER_M, V1_YAW_JITTER_RAD


@pytest.fixture(scope="module")
def scene():
    return make_scene("toolbox-v1")


def _yaw(scene, body):
    return half_turn_yaw(scene.data.xmat[scene.model.body(body).id])


def test_presented_items_are_spread_over_the_stated_ranges(scene):
    offsets, yaws = [], []
    for seed in range(60):
        scene.reset(np.random.default_rng(seed))
        for kind in ("board", "screw"):
            offset = scene.body_position(f"{kind}_0")[:2] - scene.slot_position(kind)
            offsets.append(offset)
            np.testing.assert_allclose(scene.presented_xy[kind], scene.slot_position(kind) + offset)
        yaws.append(_yaw(scene, "board_0"))
        assert abs(_yaw(scene, "screw_0")) < 1e-9
    offsets, yaws = np.array(offsets), np.array(yaws)
    assert np.abs(offsets).max() <= V1_OBJECT_JITTER_M
    assert np.abs(offsets).max(axis=0).min() > 0.8 * V1_OBJECT_JITTER_M  # the range is used
    assert np.abs(yaws).max() <= V1_YAW_JITTER_RAD
    assert yaws.max() > 0.8 * V1_YAW_JITTER_RAD and yaws.min() < -0.8 * V1_YAW_JITTER_RAD


def test_board_context_holds_its_yaw(scene):
    scene.reset(np.random.default_rng(5))
    context = scene_context(scene, "take_board")
    assert context.shape == (3,)
    np.testing.assert_allclose(context[:2], scene.body_position("board_0")[:2])
    assert context[2] == pytest.approx(_yaw(scene, "board_0"))
    assert scene_context(scene, "take_screw").shape == (2,)


@pytest.mark.parametrize("yaw", [0.0, 0.4, -1.2, np.pi - 0.3, np.pi / 2 + 0.1])
def test_half_turn_yaw_is_the_yaw_modulo_a_half_turn(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    got = half_turn_yaw(rotation.ravel())
    assert -np.pi / 2 <= got < np.pi / 2
    assert np.isclose(np.cos(2 * (got - yaw)), 1.0)


def _board_in_zone(scene, speed):
    scene.reset(np.random.default_rng(0))
    scene.place_free_body("board_0", np.array([*HANDOVER_CENTER, HANDOVER_TOP_M + 0.012]))
    dof = scene.model.jnt_dofadr[scene.model.body("board_0").jntadr[0]]
    scene.data.qvel[dof] = speed
    mujoco.mj_forward(scene.model, scene.data)


def test_person_takes_an_item_only_at_rest(scene):
    _board_in_zone(scene, 0.1)
    scene.after_primitive("open_board")
    assert scene.handed == []
    _board_in_zone(scene, 0.0)
    scene.after_primitive("open_board")
    assert scene.handed == ["board"] and scene.handed_items == ["board_0"]


def test_screw_off_the_table_comes_to_rest_on_the_floor(scene):
    scene.reset(np.random.default_rng(0))
    # Lying on its side, rolling off the table's edge.
    scene.place_free_body("screw_0", np.array([1.15, 0.3, 0.03]))
    adr = scene.model.jnt_qposadr[scene.model.body("screw_0").jntadr[0]]
    scene.data.qpos[adr + 3 : adr + 7] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]
    dof = scene.model.jnt_dofadr[scene.model.body("screw_0").jntadr[0]]
    scene.data.qvel[dof] = 0.5
    mujoco.mj_forward(scene.model, scene.data)
    mujoco.mj_step(scene.model, scene.data, nstep=1500)  # 6 s
    position = scene.body_position("screw_0")
    assert -0.76 < position[2] < -0.70  # on the floor (at -0.75), not falling
    assert np.linalg.norm(scene.data.qvel[dof : dof + 6]) < 0.05  # rolling friction stopped it
    assert np.linalg.norm(position[:2]) < 3.0


def test_v1_model_fixes_and_v0_model_unchanged():
    v1 = make_scene("toolbox-v1").model
    v0 = make_scene("toolbox").model
    assert v1.geom("floor_collision").contype == 1
    assert "floor_collision" not in [v0.geom(i).name for i in range(v0.ngeom)]
    for i in range(4):
        head = v1.geom(f"screw_{i}_head")
        assert head.contype == 1 and head.condim == 6 and v1.geom(f"screw_{i}").condim == 6
        assert v1.geom(f"screw_{i}").friction[2] > 0
        screw = v0.body(f"screw_{i}").id
        colliding = (v0.geom_bodyid == screw) & (v0.geom_contype > 0)
        assert colliding.sum() == 1 and v0.geom_condim[colliding][0] == 4
        # The 40 g v0's MJCF states for the screw (its visual head added 14 g by density).
        assert v1.body(f"screw_{i}").mass == pytest.approx(0.04)
