"""``MPGrammar/ToolboxAssembly-v1``: language, masks from the physical state, the contextual
library; whole episodes (slow)."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the MPGrammar IDs
from envs.toolbox.logic_v1 import VALID_ORDERS
from envs.toolbox.measure_v1 import demonstrator_episodes, random_episodes, replay_episodes

ENV_ID = "MPGrammar/ToolboxAssembly-v1"


@pytest.fixture(scope="module")
def env():
    env = gym.make(ENV_ID).unwrapped
    yield env
    env.close()


def test_language_is_the_rule_s_14_assemblies(env):
    language = env.valid_sequences()
    assert len(language) == len(set(language)) == 14
    orders = {tuple(p.removeprefix("give_") for p in s if p.startswith("give_")) for s in language}
    assert orders == set(VALID_ORDERS)
    v0 = gym.make("MPGrammar/ToolboxAssembly-v0").unwrapped.valid_sequences()
    assert len(v0) == 3 and len(set(v0) & set(language)) == 2  # SBSBSBSB is not valid in v1


def test_library_is_contextual_and_covers_every_primitive(env):
    library = env.library
    assert set(env.primitive_names) <= set(library.names)
    assert library["take_board"].context.names == ("board.x", "board.y", "board.yaw")
    assert library["take_screw"].context.names == ("screw.x", "screw.y")
    contextual = [name for name in library.names if library[name].context is not None]
    assert sorted(contextual) == ["take_board", "take_screw"]


def test_closed_is_read_from_the_fingers_not_the_command(env):
    env.reset(seed=0)
    names = env.primitive_names
    env.data.ctrl[7:9] = 0.0  # commanded closed, fingers still open
    mask = env.action_masks()
    assert mask[names.index("close_board")] and not mask[names.index("open_board")]
    env.data.qpos[env.scene.finger_qpos_adr] = 0.01  # fingers closed (2 cm)
    mask = env.action_masks()
    assert not mask[names.index("close_board")] and mask[names.index("open_board")]


def test_an_item_far_from_its_slot_is_still_offered(env):
    # Find a reset whose board lies farther than v0's 4 cm radius from the slot.
    for seed in range(200):
        env.reset(seed=seed)
        offset = env.scene.body_position("board_0")[:2] - env.scene.slot_position("board")
        if np.linalg.norm(offset) > 0.045:
            break
    else:
        pytest.fail("no reset put the board 4.5 cm from its slot")
    assert env.action_masks()[env.primitive_names.index("take_board")]


def test_wrong_order_terminates_without_reward():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    env.scene.handed.append("screw")  # as if the person had taken a screw first
    env.scene.handed_items.append("screw_0")
    _, reward, terminated, _, info = env.step(env.primitive_names.index("home"))
    assert terminated and reward == 0.0 and info["reason"] == "wrong_order"
    env.close()


@pytest.mark.slow
def test_demonstrator_and_contextual_replay_succeed_in_random_situations():
    demos = demonstrator_episodes(3, seed=1)
    assert all(e.success and e.sane and e.in_world for e in demos), demos
    replays = replay_episodes(3, seed=1)
    assert all(e.success and e.sane and e.in_world for e in replays), replays


@pytest.mark.slow
@pytest.mark.parametrize("masked", [False, True])
def test_random_episodes_stay_sane_and_in_the_world(masked):
    episodes = random_episodes(2, masked, seed=1)
    assert all(e.sane and e.in_world for e in episodes), episodes
    assert all(e.reason for e in episodes)  # each ended: terminated or truncated


@pytest.mark.slow
def test_demos_command_records_contexts_and_a_contextual_library(tmp_path):
    from envs.recording import load_trajectories
    from envs.registry import get_task
    from primitives.library import PrimitiveLibrary

    output = get_task("toolbox-v1").record_and_learn(2, 3, tmp_path)
    task, demos = load_trajectories(output.trajectories_path)
    assert task == "toolbox-v1" and len(demos) == 2
    language = set(gym.make(ENV_ID).unwrapped.valid_sequences())
    for demo in demos:
        assert demo.labels in language
        contexts = [c for c in demo.contexts if c is not None]
        assert len(contexts) == 8 and {len(c) for c in contexts} == {2, 3}
    library = PrimitiveLibrary.load(output.library_path)
    assert library["take_board"].context.names == ("board.x", "board.y", "board.yaw")
    lines = output.demos_path.read_text().splitlines()
    assert len([line for line in lines if line and not line.startswith("#")]) == 2
