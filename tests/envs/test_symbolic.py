"""The physics-free twins (``envs.symbolic``): same spaces as physics, same masks, rewards and
endings on the demonstrated sequences, no MuJoCo, and the wrapper that shows physics to a
twin-trained policy."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.errors import EnvError
from envs.kitchen.logic import sequence_order, task_sequence, valid_orders
from envs.kitchen.logic import valid_sequences as kitchen_valid_sequences
from envs.registry import get_task, task_for_env, tasks, twin_env_id
from envs.symbolic import SymbolicEnv, SymbolicObservation
from envs.tictactoe.logic import DEMONSTRATED_TURNS
from envs.toolbox.logic import DEMONSTRATED_ASSEMBLIES

# Every task with a twin (the v1 tasks have none yet; tests/envs/test_registry.py checks which).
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
        "toolbox": "MPGrammar/ToolboxAssemblySymbolic-v0",
        "kitchen": "MPGrammar/KitchenPrimitivesSymbolic-v0",
    }
    assert twin_env_id("X/Y-v12") == "X/YSymbolic-v12"
    with pytest.raises(EnvError, match="version"):
        twin_env_id("X/Y")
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


@pytest.mark.parametrize("task", sorted(TWINS))
def test_demonstrated_sequences_succeed_in_the_twin(task: str) -> None:
    """The demonstrations (the kitchen: every valid sequence of every pair of subtasks)."""
    kitchen = task == "kitchen"
    env = gym.make(TWINS[task], **({"n_tasks": 2} if kitchen else {}))
    sequences = kitchen_valid_sequences(2) if kitchen else get_task(task).demonstrations
    for seed, sequence in enumerate(sequences):
        order = sequence_order(sequence)
        env.reset(seed=seed, options={"tasks": list(order)} if kitchen and order else None)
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
        assert total == pytest.approx({"tictactoe": 1.0, "toolbox": 1.0, "kitchen": 2.0}[task])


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
