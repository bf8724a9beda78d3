"""The physics-free twins (``envs.symbolic``): same spaces as physics, same masks, rewards and
endings on the demonstrated sequences, no MuJoCo, and the wrapper that shows physics to a
twin-trained policy."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.errors import EnvError
from envs.kitchen.logic import sequence_order, task_sequence, valid_orders
from envs.kitchen.logic import valid_sequences as kitchen_valid_sequences
from envs.registry import get_task, task_for_env, tasks
from envs.symbolic import SymbolicEnv, SymbolicObservation
from envs.tictactoe.logic import CELLS, DEMONSTRATED_TURNS, draw_situation_v1, turn
from envs.toolbox.logic import DEMONSTRATED_ASSEMBLIES
from envs.toolbox.logic_v1 import ASSEMBLIES as ASSEMBLIES_V1

# Every task has a twin (tests/envs/test_registry.py checks it).
TWINS = {task.name: task.twin_env_id for task in tasks().values() if task.twin_env_id}
SECTIONS = ("## Description", "## Action Space", "## Observation Space", "## Rewards")


def _episode(env: gym.Env, sequence: tuple[str, ...], seed: int) -> list[tuple]:
    """Per step: reward, terminated, truncated, success, reason, mask, symbolic fields."""
    base = env.unwrapped
    fields = get_twin(base.task).symbolic_fields
    env.reset(seed=seed)
    rows = []
    for name in sequence:
        obs, reward, terminated, truncated, info = env.step(base.primitive_names.index(name))
        symbolic = np.concatenate([obs[base.layout[f]] for f in fields])
        rows.append(
            (
                reward,
                terminated,
                truncated,
                info["is_success"],
                info["reason"],
                tuple(info["action_mask"]),
                tuple(np.round(symbolic, 6)),
            )
        )
        if terminated or truncated:
            break
    return rows


def get_twin(task: str) -> type[SymbolicEnv]:
    return type(gym.make(get_task(task).twin_env_id).unwrapped)


def test_twin_ids_are_derived_from_the_task_ids() -> None:
    assert TWINS == {
        "tictactoe": "MPGrammar/TicTacToeTurnSymbolic-v0",
        "tictactoe-v1": "MPGrammar/TicTacToeTurnSymbolic-v1",
        "toolbox": "MPGrammar/ToolboxAssemblySymbolic-v0",
        "toolbox-v1": "MPGrammar/ToolboxAssemblySymbolic-v1",
        "kitchen": "MPGrammar/KitchenPrimitivesSymbolic-v0",
    }
    spec = replace(get_task("tictactoe"), name="x", env_id="X/Y-v12")
    assert spec.twin_env_id == "X/YSymbolic-v12"
    assert replace(spec, twin_entry_point="").twin_env_id == ""
    with pytest.raises(EnvError, match="task 'x': env ID 'X/Y' has no -v<N> version"):
        replace(spec, env_id="X/Y")
    assert replace(spec, env_id="X/Y", twin_entry_point="").twin_env_id == ""
    for name, twin in TWINS.items():
        assert task_for_env(twin) is get_task(name)


@pytest.mark.parametrize("task", sorted(TWINS))
def test_twin_has_the_physics_spaces_and_documentation(task: str) -> None:
    twin = gym.make(TWINS[task]).unwrapped
    doc = type(twin).__doc__ or ""
    for section in SECTIONS:
        assert section in doc, section
    physics = gym.make(get_task(task).env_id)
    assert twin.primitive_names == physics.unwrapped.primitive_names
    assert twin.action_space == physics.action_space
    assert twin.observation_space == physics.observation_space
    assert twin.max_primitives == physics.unwrapped.max_primitives
    assert twin.layout.names() == physics.unwrapped.layout.names()
    physics.close()
    obs, info = twin.reset(seed=0)
    assert twin.observation_space.contains(obs)
    assert info["action_mask"].dtype == np.bool_


@pytest.mark.parametrize("task", sorted(TWINS))
def test_twins_import_no_physics(task: str) -> None:
    code = (
        "import sys, gymnasium as gym\n"
        "import envs\n"
        f"env = gym.make({TWINS[task]!r})\n"
        "env.reset(seed=0); env.step(0)\n"
        "assert 'mujoco' not in sys.modules, 'mujoco imported'\n"
        "assert 'gymnasium_robotics' not in sys.modules\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def _valid_episodes(task: str) -> list[tuple[tuple[str, ...], int, dict | None]]:
    """(sequence, reset seed, reset options) of valid sequences: the demonstrations (the
    kitchen: every valid sequence of every pair of subtasks; tic-tac-toe v1: every valid turn,
    each in a situation that admits it, set through ``reset(options=...)``)."""
    if task == "kitchen":
        return [
            (sequence, seed, {"tasks": list(sequence_order(sequence))})
            for seed, sequence in enumerate(kitchen_valid_sequences(2))
        ]
    if task == "tictactoe-v1":
        return [
            (sequence, seed, {"stocked": (sequence[0].removeprefix("pick_"),), "taken": taken})
            for seed, sequence in enumerate(get_task(task).language)
            for taken in [tuple(c for c in CELLS if c != sequence[2].removeprefix("place_"))[:6]]
        ]
    return [(sequence, seed, None) for seed, sequence in enumerate(get_task(task).demonstrations)]


@pytest.mark.parametrize("task", sorted(TWINS))
def test_valid_sequences_succeed_in_the_twin(task: str) -> None:
    kitchen = task == "kitchen"
    env = gym.make(TWINS[task], **({"n_tasks": 2} if kitchen else {}))
    episodes = _valid_episodes(task)
    assert episodes
    for sequence, seed, options in episodes:
        env.reset(seed=seed, options=options)
        names = env.unwrapped.primitive_names
        total = 0.0
        for i, name in enumerate(sequence):
            assert env.unwrapped.action_masks()[names.index(name)], (sequence, i)
            _, reward, terminated, truncated, info = env.step(names.index(name))
            total += reward
            assert not truncated
            if terminated:  # the toolbox ends when the last item is taken, before its home
                break
        assert info["is_success"] and i >= len(sequence) - 2, sequence
        assert total == pytest.approx(2.0 if kitchen else 1.0)


def test_wrong_orders_fail_in_the_twin() -> None:
    env = gym.make(TWINS["toolbox"])
    names = env.unwrapped.primitive_names
    env.reset(seed=0)
    screw = ("take_screw", "close_screw", "give_screw", "open_screw", "home")
    for name in screw * 2:
        _, reward, terminated, _, info = env.step(names.index(name))
        if terminated:
            break
    assert terminated and info["reason"] == "wrong_order" and not info["is_success"]
    # v1's ballot rule: a screw first has no board to fasten, board-screw-screw breaks it too.
    board = ("take_board", "close_board", "give_board", "open_board", "home")
    for order in ([screw], [board, screw, screw]):
        toolbox_v1 = gym.make(TWINS["toolbox-v1"])
        toolbox_v1.reset(seed=0)
        for name in (p for unit in order for p in unit):
            _, reward, terminated, _, info = toolbox_v1.step(names.index(name))
            if terminated:
                break
        assert terminated and info["reason"] == "wrong_order" and reward == 0.0
    # The hinge door first blocks the slide door: the kitchen twin ends without success.
    kitchen = gym.make(TWINS["kitchen"], tasks=["slide cabinet", "hinge cabinet"])
    kitchen.reset(seed=0)
    for name in task_sequence(["hinge cabinet"]):
        _, _, terminated, _, info = kitchen.step(kitchen.unwrapped.primitive_names.index(name))
    assert terminated and info["reason"] == "blocked"


def test_infeasible_primitive_is_a_counted_no_op_in_the_twin() -> None:
    env = gym.make(TWINS["tictactoe"], max_primitives=2)
    names = env.unwrapped.primitive_names
    obs, _ = env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(names.index("place_left"))
    assert not info["feasible"] and reward == 0.0 and not terminated and not truncated
    assert info["reward_terms"] == {"turn": 0.0} and info["physics_steps"] == 0
    _, _, _, truncated, _ = env.step(names.index("open"))
    assert truncated


def test_kitchen_twin_draws_the_physics_subtask_sets() -> None:
    """The seeds' subtask sets as the physics env draws them (``test_env`` in tests/envs/kitchen
    pins the physics draw; these are its sets for seeds 0..2, measured)."""
    env = gym.make(TWINS["kitchen"])
    drawn = [env.reset(seed=seed)[1]["tasks"] for seed in range(3)]
    assert drawn == [
        ("kettle", "light switch", "hinge cabinet", "bottom burner"),
        ("microwave", "light switch", "slide cabinet", "top burner"),
        ("microwave", "kettle", "light switch", "top burner"),
    ]
    assert env.unwrapped.valid_sequences() == kitchen_valid_sequences(4)


def _agree(task: str, sequences: list[tuple[str, ...]], seeds: list[int], **kwargs) -> None:
    physics = gym.make(get_task(task).env_id, **kwargs)
    twin = gym.make(TWINS[task], **kwargs)
    try:
        for sequence, seed in zip(sequences, seeds, strict=True):
            assert _episode(physics, sequence, seed) == _episode(twin, sequence, seed), sequence
    finally:
        physics.close()


def test_twin_agrees_with_physics_on_the_demonstrated_turns() -> None:
    """Every step of the four demonstrated turns: the same reward, ending, mask and symbolic
    observation entries."""
    _agree("tictactoe", list(DEMONSTRATED_TURNS), [0, 1, 2, 3])


def test_twin_agrees_with_physics_on_a_demonstrated_assembly() -> None:
    _agree("toolbox", [DEMONSTRATED_ASSEMBLIES[2]], [5])


def _turns_v1(seeds: range) -> list[tuple[str, ...]]:
    """A valid turn for each seed's v1 situation (``draw_situation_v1``, as both envs draw it),
    varying the source and the cell with the seed."""
    turns = []
    for seed in seeds:
        situation = draw_situation_v1(np.random.default_rng(seed))
        free = [c for c in CELLS if c not in situation.taken]
        turns.append(
            turn(situation.stocked[seed % len(situation.stocked)], free[3 * seed % len(free)])
        )
    return turns


def test_twin_v1_draws_the_physics_situations() -> None:
    physics = gym.make(get_task("tictactoe-v1").env_id)
    twin = gym.make(TWINS["tictactoe-v1"])
    try:
        for seed in range(20):
            physics.reset(seed=seed)
            scene = physics.unwrapped.scene
            info = twin.reset(seed=seed)[1]
            assert (info["stocked"], info["taken"]) == (
                scene.stocked_at_reset,
                scene.taken_at_reset,
            )
    finally:
        physics.close()


def test_tictactoe_twin_v1_agrees_with_physics() -> None:
    """Eight seeds' valid turns, and sequences no demonstration holds that the twin models as
    measured (a stone carried from cell to cell, a source picked again from its own pose, two
    stones moved): every step agrees."""
    seeds = range(8)
    others = [
        (("pick_far", "close", "place_cell4", "place_cell8", "open", "home"), 0),
        (("pick_far", "close", "place_cell1", "place_cell8", "open", "home"), 1),
        (("pick_far", "close", "open", "close", "open", "pick_far"), 0),
        (
            (
                "pick_near",
                "close",
                "place_cell4",
                "open",
                "pick_far",
                "close",
                "place_cell5",
                "open",
            ),
            3,
        ),
    ]
    _agree(
        "tictactoe-v1",
        [*_turns_v1(seeds), *(sequence for sequence, _ in others)],
        [*seeds, *(seed for _, seed in others)],
    )


def test_toolbox_twin_v1_agrees_with_physics() -> None:
    """Three of the 14 ballot orders in three randomised situations, and v1's takes from
    elsewhere than home: a board straight from the tray and from the screw's slot (physics
    hands it in 28-30 of 30 resets), a screw straight from the tray (in a reset where physics
    misses it, as the twin always does) and again from its own slot (missed in all 10)."""
    board = ("take_board", "close_board", "give_board", "open_board")
    screw = ("take_screw", "close_screw", "give_screw", "open_screw")
    others = [
        ((*board, *board, "home"), 3),
        (("take_screw", "close_screw", "open_screw", *board, "home"), 4),
        ((*board, *screw, "home"), 1),
        ((*board, "home", "take_screw", "close_screw", "open_screw", *screw, "home"), 5),
    ]
    _agree(
        "toolbox-v1",
        [ASSEMBLIES_V1[0], ASSEMBLIES_V1[13], ASSEMBLIES_V1[6], *(seq for seq, _ in others)],
        [0, 1, 2, *(seed for _, seed in others)],
    )


def test_tictactoe_twin_v1_situation_masks_and_failures() -> None:
    env = gym.make(TWINS["tictactoe-v1"])
    names = env.unwrapped.primitive_names
    _, info = env.reset(seed=0, options={"stocked": ["far"], "taken": ["cell1", "cell4"]})
    assert (info["stocked"], info["taken"]) == (("far",), ("cell1", "cell4"))
    mask = dict(zip(names, info["action_mask"], strict=True))
    assert mask["pick_far"] and not mask["pick_near"] and not mask["open"]
    for name in ("pick_far", "close"):
        _, _, _, _, info = env.step(names.index(name))
    mask = dict(zip(names, info["action_mask"], strict=True))
    assert not mask["place_cell1"] and not mask["place_cell4"] and mask["place_cell0"]
    # Released at home, the stone falls outside the cells (physics: a valid turn in 22 of 60).
    for name in ("home", "open"):
        _, reward, terminated, _, info = env.step(names.index(name))
    assert terminated and info["reason"] == "stone_outside_board" and reward == 0.0
    env.reset(seed=0, options={"stocked": ["near"], "taken": []})
    for name in ("pick_near", "close", "home", "open"):
        _, reward, terminated, _, info = env.step(names.index(name))
    assert terminated and info["reason"] == "stone_outside_board" and reward == 0.0
    # Put back where it was picked, the stone is still at its source: no turn, no failure.
    env.reset(seed=0, options={"stocked": ["near"], "taken": []})
    for name in ("pick_near", "close", "open", "home"):
        _, reward, terminated, truncated, info = env.step(names.index(name))
    assert not terminated and reward == 0.0 and info["action_mask"][names.index("pick_near")]
    for bad in ({"stocked": []}, {"stocked": ["near", "near"]}, {"taken": CELLS[:7]}, {"x": 1}):
        with pytest.raises(EnvError, match="not a v1 situation"):
            env.reset(options={"stocked": ["near"], **bad})


@pytest.mark.slow
def test_twin_agrees_with_physics_on_every_demonstrated_assembly() -> None:
    _agree("toolbox", list(DEMONSTRATED_ASSEMBLIES), [0, 1, 2])


@pytest.mark.slow
def test_twin_agrees_with_physics_on_a_kitchen_task() -> None:
    """Seed 0 asks for the same four subtasks in both; one valid order of them."""
    tasks_asked = gym.make(TWINS["kitchen"]).reset(seed=0)[1]["tasks"]
    _agree("kitchen", [task_sequence(valid_orders(tasks_asked)[0])], [0])


def test_symbolic_observation_keeps_only_the_twin_fields() -> None:
    physics = gym.make(get_task("tictactoe").env_id)
    twin = gym.make(TWINS["tictactoe"])
    wrapped = SymbolicObservation(physics, twin.unwrapped.symbolic_fields)
    obs, _ = wrapped.reset(seed=0)
    twin_obs, _ = twin.reset(seed=0)
    np.testing.assert_allclose(obs, twin_obs)  # at reset the symbolic state is the same
    raw, _ = physics.reset(seed=0)
    assert np.abs(raw - obs).max() > 0.1  # the joints and poses are gone
    np.testing.assert_array_equal(wrapped.action_masks(), physics.unwrapped.action_masks())
    with pytest.raises(EnvError, match="not in the layout"):
        SymbolicObservation(physics, ["no_such_field"])
    physics.close()


def test_toolbox_take_grasps_only_when_it_starts_at_home() -> None:
    """In physics a screw taken straight from the tray (or from its slot again) is pushed
    aside or dropped; the twin makes any take that does not start at home miss its grasp."""
    env = gym.make(TWINS["toolbox"])
    names = env.unwrapped.primitive_names
    env.reset(seed=0)
    for name in ("take_screw", "close_screw", "give_screw", "open_screw"):
        env.step(names.index(name))
    for name in ("take_screw", "close_screw"):  # from the tray, not from home
        _, _, _, _, info = env.step(names.index(name))
    assert not info["action_mask"][names.index("give_screw")]  # nothing held
    for name in ("open_screw", "home", "take_screw", "close_screw"):
        _, _, _, _, info = env.step(names.index(name))
    assert info["action_mask"][names.index("give_screw")]  # from home it holds
    for name in ("give_screw", "open_screw", "take_board", "close_board"):
        _, _, _, _, info = env.step(names.index(name))
    assert info["action_mask"][names.index("give_board")]  # a board holds from the tray


@pytest.mark.parametrize(
    "sequence",
    [
        ("take_screw", "close_screw", "home", "open_screw"),  # released at home
        ("take_screw", "close_board", "give_board"),  # lowered at the board's height
    ],
)
def test_toolbox_item_released_away_from_tray_and_slot_is_lost(sequence) -> None:
    """In physics such an item ends on the table where the arm knocks it off later
    (``item_off_table``); the twin ends the episode at once."""
    env = gym.make(TWINS["toolbox"])
    names = env.unwrapped.primitive_names
    env.reset(seed=0)
    for name in sequence:
        _, reward, terminated, _, info = env.step(names.index(name))
    assert terminated and info["reason"] == "item_off_table" and reward == 0.0
    # Released where it was grasped (the arm never moved), it stays at its slot.
    env.reset(seed=0)
    for name in ("take_screw", "close_screw", "open_screw", "home", "take_screw", "close_screw"):
        _, _, terminated, _, info = env.step(names.index(name))
    assert not terminated and info["action_mask"][names.index("give_screw")]
