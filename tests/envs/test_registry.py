"""Every registered ``MPGrammar/`` env: Gymnasium's and SB3's env checkers, registration, docs."""

from __future__ import annotations

import functools
import pickle
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.kitchen.logic import KITCHEN_PRIMITIVES
from envs.registry import SYMBOLIC_SUFFIX, task_for_env, tasks
from envs.tictactoe.logic import PRIMITIVES as TICTACTOE_PRIMITIVES
from envs.tictactoe.logic import PRIMITIVES_V1 as TICTACTOE_V1_PRIMITIVES
from envs.toolbox.logic import PRIMITIVES as TOOLBOX_PRIMITIVES

ENV_IDS = sorted(env_id for env_id in gym.registry if env_id.startswith("MPGrammar/"))
PHYSICS_IDS = [env_id for env_id in ENV_IDS if SYMBOLIC_SUFFIX not in env_id]
TWIN_IDS = [env_id for env_id in ENV_IDS if SYMBOLIC_SUFFIX in env_id]
MAX_PRIMITIVES = {
    "MPGrammar/TicTacToeTurn-v0": 10,
    "MPGrammar/TicTacToeTurn-v1": 10,
    "MPGrammar/ToolboxAssembly-v0": 60,
    "MPGrammar/ToolboxAssembly-v1": 60,
    "MPGrammar/KitchenPrimitives-v0": 24,
}
PRIMITIVES = {
    "MPGrammar/TicTacToeTurn-v0": TICTACTOE_PRIMITIVES,
    "MPGrammar/TicTacToeTurn-v1": TICTACTOE_V1_PRIMITIVES,
    "MPGrammar/ToolboxAssembly-v0": TOOLBOX_PRIMITIVES,
    "MPGrammar/ToolboxAssembly-v1": TOOLBOX_PRIMITIVES,
    "MPGrammar/KitchenPrimitives-v0": KITCHEN_PRIMITIVES,
}
SECTIONS = (
    "## Description",
    "## Action Space",
    "## Observation Space",
    "## Rewards",
    "## Starting State",
    "## Episode End",
    "## Arguments",
)


def test_every_task_and_its_twin_are_registered() -> None:
    """Every task, v0 and v1, has a physics-free twin."""
    assert sorted(PRIMITIVES) == PHYSICS_IDS
    assert sorted(task.env_id for task in tasks().values()) == PHYSICS_IDS
    assert sorted(task.twin_env_id for task in tasks().values()) == TWIN_IDS
    for env_id in PHYSICS_IDS:
        name, _, version = env_id.rpartition("-v")
        twin = f"{name}{SYMBOLIC_SUFFIX}-v{version}"
        assert task_for_env(env_id) is task_for_env(twin) is not None
        assert task_for_env(env_id).twin_env_id == twin


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id: str) -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id)
    try:
        check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id: str) -> None:
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(env_id)
    try:
        check_env(env.unwrapped, warn=False)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", PHYSICS_IDS)
def test_action_order_documentation_and_layout(env_id: str) -> None:
    env = gym.make(env_id)
    base = env.unwrapped
    assert base.primitive_names == PRIMITIVES[env_id]
    assert env.action_space == gym.spaces.Discrete(len(PRIMITIVES[env_id]))
    assert env.observation_space.shape == (base.layout.size,)
    doc = type(base).__doc__ or ""
    for section in SECTIONS:
        assert section in doc, section
    for name in (*base.layout.names(), *base.primitive_names):
        assert f"`{name}`" in doc, name
    # The documented index ranges are the layout's slices.
    documented = {
        name: (int(first), int(last or first))
        for first, last, name in re.findall(r"\|\s*(\d+)(?:-(\d+))?\s*\|\s*`(\w+)`", doc)
    }
    actions = {
        name: first for name, (first, _) in documented.items() if name in base.primitive_names
    }
    assert actions == {name: i for i, name in enumerate(base.primitive_names)}
    for name in base.layout.names():
        piece = base.layout[name]
        assert documented[name] == (piece.start, piece.stop - 1), name
    assert f"({base.layout.size},)" in doc
    assert base.max_primitives == MAX_PRIMITIVES[env_id]
    assert gym.make(env_id).unwrapped.library is base.library  # loaded once per process
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and np.isfinite(obs).all()
    mask = base.action_masks()
    assert mask.dtype == np.bool_ and mask.shape == (len(base.primitive_names),)
    np.testing.assert_array_equal(info["action_mask"], mask)
    env.close()


def test_import_is_light_and_make_needs_no_prior_import() -> None:
    code = (
        "import sys, gymnasium as gym\n"
        "import envs\n"
        "assert 'mujoco' not in sys.modules and 'primitives' not in sys.modules\n"
        "env = gym.make('envs:MPGrammar/TicTacToeTurn-v0')\n"
        "print(type(env.unwrapped).__name__)\n"
    )
    fresh = (
        "import gymnasium as gym\n"
        "print(type(gym.make('envs:MPGrammar/ToolboxAssembly-v0').unwrapped).__name__)\n"
    )
    for source, expected in [(code, "TicTacToeTurnEnv"), (fresh, "ToolboxAssemblyEnv")]:
        result = subprocess.run(
            [sys.executable, "-c", source], capture_output=True, text=True, timeout=120
        )
        assert result.returncode == 0, result.stderr
        assert result.stdout.strip().splitlines()[-1] == expected


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickled_env_continues_identically(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=3)
    names = env.primitive_names
    first = names[0]
    env.step(names.index(first))
    clone = pickle.loads(pickle.dumps(env))
    for action in (names.index(first), len(names) - 1, 0):
        expected = env.step(action)
        got = clone.step(action)
        np.testing.assert_array_equal(got[0], expected[0])
        assert got[1:4] == expected[1:4]
    np.testing.assert_array_equal(clone.np_random.random(3), env.np_random.random(3))


def test_unknown_action_is_a_clear_error() -> None:
    from envs.errors import EnvError

    env = gym.make("MPGrammar/TicTacToeTurn-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(EnvError, match="not in 0..6"):
        env.step(7)
    with pytest.raises(EnvError, match="not in 0..6"):
        env.step(0.5)


# A partial of gym.make pickles by reference, and "envs:" makes a spawned worker import envs.
_make_tictactoe = functools.partial(gym.make, "envs:MPGrammar/TicTacToeTurn-v0")


@pytest.mark.slow
def test_vector_envs_in_subprocesses_match_one_process() -> None:
    """gymnasium's AsyncVectorEnv and SB3's SubprocVecEnv (2 workers) give the single env's obs."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    actions = [0, 5, 2]  # pick_near close place_left
    single = _make_tictactoe()
    expected = []
    for seed in (11, 12):
        obs, _ = single.reset(seed=seed)
        trajectory = [obs]
        for action in actions:
            trajectory.append(single.step(action)[0])
        expected.append(np.stack(trajectory))
    expected_steps = np.stack(expected, axis=1)  # (n_steps + 1, n_envs, obs_dim)

    vec = gym.vector.AsyncVectorEnv([_make_tictactoe, _make_tictactoe])
    try:
        got = [vec.reset(seed=[11, 12])[0]]
        for action in actions:
            got.append(vec.step(np.array([action, action]))[0])
    finally:
        vec.close()
    np.testing.assert_array_equal(np.stack(got), expected_steps)

    sb3 = SubprocVecEnv([_make_tictactoe, _make_tictactoe])
    try:
        sb3.seed(11)  # SB3 seeds worker i with seed + i at the next reset
        got = [sb3.reset()]
        for action in actions:
            got.append(sb3.step(np.array([action, action]))[0])
        masks = sb3.env_method("action_masks")
    finally:
        sb3.close()
    np.testing.assert_array_equal(np.stack(got), expected_steps)
    assert [mask.tolist() for mask in masks] == [[False, False, True, True, True, False, True]] * 2


def test_maskable_ppo_reads_the_masks_through_wrappers() -> None:
    from sb3_contrib.common.maskable.utils import get_action_masks
    from stable_baselines3.common.vec_env import DummyVecEnv

    vec = DummyVecEnv([_make_tictactoe])
    vec.reset()
    np.testing.assert_array_equal(
        get_action_masks(vec), [[True, True, False, False, True, True, False]]
    )


def test_library_file_errors_name_the_file(tmp_path: Path) -> None:
    from envs.errors import EnvError

    missing = tmp_path / "missing.npz"
    with pytest.raises(EnvError, match="missing.npz: primitive library file not found"):
        gym.make("MPGrammar/TicTacToeTurn-v0", library_path=str(missing))
    # The toolbox library lacks the tic-tac-toe primitives.
    toolbox = Path(envs.__file__).parent / "toolbox" / "data" / "library.npz"
    with pytest.raises(EnvError, match="toolbox/data/library.npz: library lacks the tictactoe"):
        gym.make("MPGrammar/TicTacToeTurn-v0", library_path=str(toolbox))


THROWAWAY_INIT = """
from pathlib import Path

from envs.registry import TaskSpec

TASKS = (
    TaskSpec(
        name="throwaway",
        env_id="MPGrammar/Throwaway-v0",
        env_entry_point="mpg_throwaway.env:ThrowawayEnv",
        folder=Path(__file__).parent,
        max_episode_steps=5,
        demonstrations=(("a", "b"),),
    ),
)
"""
THROWAWAY_ENV = """
import gymnasium as gym
import numpy as np


class ThrowawayEnv(gym.Env):
    primitive_names = ("a", "b")

    def __init__(self):
        self.action_space = gym.spaces.Discrete(2)
        self.observation_space = gym.spaces.Box(0.0, 1.0, (1,), dtype=np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(1), {}

    def step(self, action):
        return np.zeros(1), 0.0, True, False, {"is_success": False}
"""


def test_a_task_from_a_new_folder_reaches_gym_make_and_the_cli(tmp_path, monkeypatch) -> None:
    """Adding a task is a folder plus one registry line: here a folder outside the tree."""
    from envs import registry
    from experiments.cli import build_parser

    folder = tmp_path / "mpg_throwaway"
    folder.mkdir()
    (folder / "__init__.py").write_text(THROWAWAY_INIT)
    (folder / "env.py").write_text(THROWAWAY_ENV)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_TASKS", dict(registry.tasks()))
    monkeypatch.setattr(registry, "TASK_PACKAGES", list(registry.TASK_PACKAGES))
    try:
        (spec,) = registry.register_task_package("mpg_throwaway")
        assert registry.get_task("throwaway") is spec
        assert registry.task_for_env("envs:MPGrammar/Throwaway-v0") is spec
        env = gym.make("MPGrammar/Throwaway-v0")
        assert env.unwrapped.primitive_names == ("a", "b")
        assert env.spec.max_episode_steps == gym.spec("MPGrammar/Throwaway-v0").max_episode_steps
        assert gym.spec("MPGrammar/Throwaway-v0").max_episode_steps == 5
        env.close()
        parser = build_parser()
        assert parser.parse_args(["demo", "throwaway"]).task == "throwaway"
        # A study runs a new task once its settings have the task's entry: not before.
        assert "throwaway" not in parser.parse_args(["compare"]).tasks
    finally:
        gym.registry.pop("MPGrammar/Throwaway-v0", None)


def test_a_task_package_without_tasks_is_refused(tmp_path, monkeypatch) -> None:
    from envs import registry
    from envs.errors import EnvError

    (tmp_path / "mpg_empty").mkdir()
    (tmp_path / "mpg_empty" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(EnvError, match="mpg_empty.*no TASKS"):
        registry.register_task_package("mpg_empty")
    with pytest.raises(EnvError, match="cannot be imported"):
        registry.register_task_package("mpg_no_such_package")


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_each_env_states_its_language(env_id: str) -> None:
    env = gym.make(env_id)
    language = env.unwrapped.valid_sequences()
    env.close()
    assert language and all(isinstance(s, tuple) and s for s in language)
    names = set(PRIMITIVES[env_id.replace(SYMBOLIC_SUFFIX, "")])
    assert {name for sequence in language for name in sequence} <= names


def test_the_v0_languages_are_the_papers_turns_and_orders() -> None:
    # Written out independently of the task modules: 4 turns, 3 orders of 8 handovers.
    turns = {
        (pick, "close", place, "open", "home")
        for pick in ("pick_near", "pick_far")
        for place in ("place_left", "place_right")
    }
    item = {
        letter: (f"take_{kind}", f"close_{kind}", f"give_{kind}", f"open_{kind}", "home")
        for letter, kind in (("B", "board"), ("S", "screw"))
    }
    orders = {
        tuple(p for c in order for p in item[c]) for order in ("BSBSBSBS", "SBSBSBSB", "BBSBSBSS")
    }
    for env_id, expected in (
        ("MPGrammar/TicTacToeTurn-v0", turns),
        ("MPGrammar/ToolboxAssembly-v0", orders),
    ):
        env = gym.make(env_id)
        assert set(env.unwrapped.valid_sequences()) == expected, env_id
        env.close()
