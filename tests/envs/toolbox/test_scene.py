"""The toolbox scene's person and dispenser bookkeeping."""

import mujoco
import numpy as np

from envs.registry import make_scene
from envs.toolbox.scene import HANDOVER_CENTER, HANDOVER_TOP_M, ITEMS


def test_released_item_in_the_zone_is_taken_and_the_next_one_presented():
    scene = make_scene("toolbox")
    scene.reset(np.random.default_rng(0))
    slot = scene.slot_position("board")
    scene.place_free_body("board_0", np.array([*HANDOVER_CENTER, HANDOVER_TOP_M + 0.012]))
    mujoco.mj_forward(scene.model, scene.data)
    scene.after_primitive("open_board")
    assert scene.handed == ["board"] and scene.handed_items == ["board_0"]
    assert scene.presented == {"board": 1, "screw": 0}
    assert np.linalg.norm(scene.body_position("board_1")[:2] - slot) < 0.015
    assert scene.body_position("board_0")[0] > 1.0  # in the person's bin, out of reach
    # Taken items are out of play: no collisions, gravity compensated, so they stay put.
    geoms = scene.model.geom_bodyid == scene.model.body("board_0").id
    assert not scene.model.geom_contype[geoms].any()
    before = scene.data.qpos.copy()
    mujoco.mj_step(scene.model, scene.data, nstep=100)
    board_0 = scene.model.jnt_qposadr[scene.model.body("board_0").jntadr[0]]
    np.testing.assert_allclose(
        scene.data.qpos[board_0 : board_0 + 3], before[board_0 : board_0 + 3]
    )


def test_item_outside_the_zone_is_not_taken_and_reset_restores_the_supply():
    scene = make_scene("toolbox")
    scene.reset(np.random.default_rng(0))
    scene.place_free_body("screw_0", np.array([0.3, 0.0, 0.035]))  # dropped on the table
    mujoco.mj_forward(scene.model, scene.data)
    scene.after_primitive("open_screw")
    assert scene.handed == []
    assert scene.presented["screw"] == 1  # it left the slot: the dispenser presents the next
    scene.reset(np.random.default_rng(0))
    assert scene.presented == {"board": 0, "screw": 0} and scene.handed == []
    in_play = [
        item
        for items in ITEMS.values()
        for item in items
        if scene.model.geom_contype[scene.model.geom_bodyid == scene.model.body(item).id].any()
    ]
    assert in_play == ["board_0", "screw_0"]
