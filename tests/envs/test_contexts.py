"""Contexts in the scenes: recording them, the contextual executor, object offsets, v0 libraries."""

import json

import mujoco
import numpy as np
import pytest

from envs.contexts import (
    ObjectOffsets,
    context_names,
    execute_in_context,
    fit_contextual_library,
    primitive_context,
    record_contextual_demonstrations,
    scene_context,
    success_against_offset,
)
from envs.errors import EnvError
from envs.executor import PrimitiveExecutor, plan_primitive
from envs.recording import load_trajectories, save_trajectories
from envs.registry import get_task, make_scene
from primitives.errors import PrimitiveError
from primitives.library import PrimitiveLibrary


@pytest.fixture(scope="module")
def demos():
    # Two demonstrations of each of the four turns (4 per pick, enough for a 2-D context),
    # objects jittered by +-8 cm (about 3 s).
    return record_contextual_demonstrations("tictactoe", 8, seed=5)


@pytest.fixture(scope="module")
def library(demos):
    return fit_contextual_library("tictactoe", demos)


def test_recorded_contexts_are_the_stone_positions_when_each_pick_started(demos):
    for demo in demos:
        assert demo.contexts is not None and len(demo.contexts) == len(demo.labels)
        for label, context in zip(demo.labels, demo.contexts, strict=True):
            assert (context is None) == (not label.startswith("pick_")), label
    # The first primitive starts right after reset: its context is where reset put the stone.
    scene = make_scene("tictactoe", object_jitter_m=0.08)
    scene.reset(np.random.default_rng(5))
    np.testing.assert_array_equal(demos[0].contexts[0], scene.body_position("stone_far")[:2])
    spread = np.ptp([d.contexts[0] for d in demos], axis=0)
    assert np.all(spread > 0.02)  # the jitter, not the default 1 cm


def test_contextual_library_has_the_pick_contexts(library):
    contextual = {p.name: p.context.names for p in library if p.context is not None}
    assert contextual == context_names("tictactoe")
    assert contextual["pick_near"] == ("stone_near.x", "stone_near.y")


def test_trajectory_file_keeps_the_contexts(demos, tmp_path):
    path = tmp_path / "trajectories.npz"
    save_trajectories(path, "tictactoe", demos)
    _, loaded = load_trajectories(path)
    for original, restored in zip(demos, loaded, strict=True):
        for a, b in zip(original.contexts, restored.contexts, strict=True):
            assert (a is None and b is None) or np.array_equal(a, b)
    save_trajectories(path, "tictactoe", [dataclass_without_contexts(d) for d in demos])
    assert all(demo.contexts is None for demo in load_trajectories(path)[1])


def dataclass_without_contexts(demo):
    import dataclasses

    return dataclasses.replace(demo, contexts=None)


def test_affine_plan_in_a_context_equals_direct_conditioning(library, plan_primitive_exact):
    # Off the demonstrations: joints moved by 0.05 rad, gripper half open, stones 5 cm and
    # -4 cm from the demonstrated mean context.
    scene = make_scene("tictactoe")
    scene.reset(np.random.default_rng(0))
    scene.data.qpos[scene.arm_qpos_adr] += np.random.default_rng(1).normal(0, 0.05, 7)
    scene.data.ctrl[7:] = 0.013
    for primitive in library:
        contexts = [None]
        if primitive.context is not None:
            contexts += [primitive.context.mean + [0.05, -0.04], primitive.context.mean]
        for context in contexts:
            fast = plan_primitive(scene, primitive, context)
            exact = plan_primitive_exact(scene, primitive, context)
            np.testing.assert_allclose(fast, exact, atol=1e-9, err_msg=primitive.name)
    pick = library["pick_near"]
    moved = plan_primitive(scene, pick, pick.context.mean + [0.05, -0.04])
    assert np.abs(moved - plan_primitive(scene, pick, pick.context.mean)).max() > 0.02


def test_context_arguments_are_checked(library, plan_primitive_exact):
    scene = make_scene("tictactoe")
    scene.reset(np.random.default_rng(0))
    for plan in (plan_primitive, plan_primitive_exact):
        with pytest.raises(PrimitiveError, match="'home' takes no context"):
            plan(scene, library["home"], [0.4, -0.3])
        with pytest.raises(PrimitiveError, match=r"'pick_near'.*stone_near.x, stone_near.y"):
            plan(scene, library["pick_near"], [0.4, -0.3, 0.0])


def test_primitive_context_reads_the_scene_and_checks_the_names(library):
    scene = make_scene("tictactoe")
    scene.reset(np.random.default_rng(2))
    near = primitive_context(scene, library["pick_near"])
    np.testing.assert_array_equal(near, scene.body_position("stone_near")[:2])
    assert primitive_context(scene, library["home"]) is None
    assert scene_context(scene, "place_left") is None
    toolbox = make_scene("toolbox")
    toolbox.reset(np.random.default_rng(2))
    with pytest.raises(EnvError, match=r"'pick_near' was learned in the context .* supplies none"):
        primitive_context(toolbox, library["pick_near"])


def test_execute_in_context_runs_the_primitive_in_the_scene_context(library):
    scene = make_scene("tictactoe", object_jitter_m=0.0)
    scene.reset(np.random.default_rng(3))
    ObjectOffsets(scene, 0.06, np.random.default_rng(4)).apply()
    executor = PrimitiveExecutor(scene, library)
    context = scene_context(scene, "pick_near")
    expected = plan_primitive(scene, library["pick_near"], context)
    steps = execute_in_context(executor, "pick_near")
    assert steps == len(expected) * 5
    np.testing.assert_allclose(scene.data.ctrl, expected[-1], atol=1e-12)


@pytest.mark.parametrize("task", ["tictactoe", "toolbox"])
def test_object_offsets_put_each_object_at_the_distance(task):
    scene = make_scene(task, object_jitter_m=0.0)
    scene.reset(np.random.default_rng(6))
    nominal = {name: scene_context(scene, name) for name in context_names(task)}
    heights = [scene.body_position(body)[2] for body in _waiting(scene)]
    offsets = ObjectOffsets(scene, 0.07, np.random.default_rng(7))
    offsets.apply()
    for name, before in nominal.items():
        assert np.linalg.norm(scene_context(scene, name) - before) == pytest.approx(0.07, abs=1e-9)
    assert [scene.body_position(body)[2] for body in _waiting(scene)] == heights
    placed = {name: scene_context(scene, name) for name in nominal}
    offsets.apply()  # nothing new at the supplies: nothing moves
    for name, where in placed.items():
        np.testing.assert_array_equal(scene_context(scene, name), where)


def _waiting(scene):
    if scene.task == "tictactoe":
        return ["stone_near", "stone_far"]
    return [f"{kind}_{scene.presented[kind]}" for kind in ("board", "screw")]


def test_dispenser_counts_a_far_presented_item_as_waiting_and_offsets_the_next():
    # The dispenser's "left its slot" is measured from where the item was put: an item presented
    # 7 cm from the slot is still waiting (it used to count as gone beyond 4 cm of the slot).
    scene = make_scene("toolbox", object_jitter_m=0.0)
    scene.reset(np.random.default_rng(8))
    offsets = ObjectOffsets(scene, 0.07, np.random.default_rng(9))
    offsets.apply()
    scene.after_primitive("home")
    assert scene.presented == {"board": 0, "screw": 0}
    scene.place_free_body("board_0", np.array([0.3, 0.0, 0.012]))  # taken away
    mujoco.mj_forward(scene.model, scene.data)
    scene.after_primitive("give_board")
    assert scene.presented["board"] == 1
    offsets.apply()
    slot = scene.slot_position("board")
    distance = np.linalg.norm(scene.body_position("board_1")[:2] - slot)
    assert distance == pytest.approx(0.07, abs=1e-9)


@pytest.mark.parametrize("task", ["tictactoe", "toolbox"])
def test_shipped_v0_libraries_load_unchanged_and_save_as_version_2(task, tmp_path):
    library = PrimitiveLibrary.load(get_task(task).library_path)
    assert all(primitive.context is None for primitive in library)
    library.save(tmp_path / "again.npz")
    with np.load(get_task(task).library_path) as shipped, np.load(tmp_path / "again.npz") as ours:
        assert json.loads(str(ours["header"])) == json.loads(str(shipped["header"]))
        assert json.loads(str(ours["header"]))["version"] == 2
        assert sorted(ours.files) == sorted(shipped.files)
        for key in shipped.files:
            np.testing.assert_array_equal(ours[key], shipped[key])


@pytest.mark.slow
def test_contextual_picks_succeed_where_the_v0_library_misses():
    # Tic-tac-toe, stones 6 cm off their supplies (10 episodes, directions seeded 0..9; library
    # from 32 demonstrations, seed 0). Measured: contextual 10/10, v0 0/10 (its ProMPs end at the
    # demonstrated grasp); thresholds 9/10 and 3/10.
    library = fit_contextual_library("tictactoe", record_contextual_demonstrations("tictactoe", 32))
    v0 = PrimitiveLibrary.load(get_task("tictactoe").library_path)
    results = success_against_offset(
        "tictactoe", {"contextual": (library, True), "v0": (v0, False)}, (0.06,), episodes=10
    )
    assert results["contextual"][0] >= 9
    assert results["v0"][0] <= 3


def test_the_end_aimed_at_is_conditioned_on_the_context(library, plan_primitive_exact):
    # A pick whose weights ignore the context (zero weight-context covariance) but whose end
    # state depends on it: the planned end can only follow the context through the end state
    # conditioned on it. Tolerance 10 % of the 5 cm x 4 cm offset's effect (the end is observed
    # with its residual covariance, not exactly).
    import dataclasses

    pick = library["pick_near"]
    blind = dataclasses.replace(
        pick,
        context=dataclasses.replace(
            pick.context, weight_cross_cov=np.zeros_like(pick.context.weight_cross_cov)
        ),
    )
    scene = make_scene("tictactoe")
    scene.reset(np.random.default_rng(0))
    offset = np.array([0.05, -0.04])
    mean = pick.context.mean
    moved = plan_primitive_exact(scene, blind, mean + offset)[-1, :7]
    still = plan_primitive_exact(scene, blind, mean)[-1, :7]
    expected = blind.end_given(mean + offset).mean[:7] - blind.end_given(mean).mean[:7]
    assert np.abs(expected).max() > 0.05
    np.testing.assert_allclose(moved - still, expected, atol=0.1 * np.abs(expected).max())


def test_env_executes_a_contextual_library_in_the_observed_context(library, tmp_path):
    from envs.tictactoe.env import TicTacToeTurnEnv

    path = tmp_path / "contextual_library.npz"
    library.save(path)
    env = TicTacToeTurnEnv(library_path=str(path))
    env.reset(seed=3)
    pick = env.library["pick_near"]
    expected = plan_primitive(env.scene, pick, scene_context(env.scene, "pick_near"))
    marginal = plan_primitive(env.scene, pick)
    env.step(env.primitive_names.index("pick_near"))
    np.testing.assert_allclose(env.data.ctrl, expected[-1], atol=1e-12)
    assert np.abs(expected[-1] - marginal[-1]).max() > 1e-3
    assert "context (stone_near.x, stone_near.y)" in env.library.follow_relation_text()
