"""The replay agent: a prefix tree of the demonstrations, choosing in proportion to counts."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from agents.errors import AgentError
from agents.pcfg_policy import PCFGPolicy
from agents.replay import ReplayAgent, build_replay
from agents.sequence_policy import SequenceState
from grammar.initial import initial_grammar

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"
TOOLBOX = "MPGrammarTest/SymbolicToolbox-v0"
NAMES = ("pick_near", "pick_far", "place_left", "place_right", "home", "close", "open")
NEAR_LEFT = ("pick_near", "close", "place_left", "open", "home")
NEAR_RIGHT = ("pick_near", "close", "place_right", "open", "home")
FAR_LEFT = ("pick_far", "close", "place_left", "open", "home")


def _indices(names):
    return tuple(NAMES.index(n) for n in names)


def test_distribution_is_the_initial_grammars_prefix_distribution():
    # Oracle: the Earley parser's prefix distribution of the initial grammar (Fig. 4a), whose
    # START -> DEMO_i probabilities are the demonstrations' relative frequencies.
    demos = [NEAR_LEFT] * 3 + [NEAR_RIGHT] + [FAR_LEFT] * 2 + [NEAR_LEFT[:2]]
    agent = ReplayAgent(demos, NAMES)
    oracle = PCFGPolicy(initial_grammar(demos), NAMES)
    prefixes = {demo[:k] for demo in demos for k in range(len(demo))}
    for prefix in sorted(prefixes):
        np.testing.assert_allclose(
            agent.action_distribution(_indices(prefix)),
            oracle.action_distribution(_indices(prefix)),
            atol=1e-12,
            err_msg=str(prefix),
        )
        probs, end = agent.model.distribution(_indices(prefix))
        want_probs, want_end = oracle.model.distribution(_indices(prefix))
        np.testing.assert_allclose(probs, want_probs, atol=1e-12)
        assert end == pytest.approx(want_end, abs=1e-12)


def test_counts_by_hand_and_under_a_mask():
    agent = ReplayAgent([NEAR_LEFT] * 3 + [FAR_LEFT], NAMES)
    first = agent.action_distribution(())
    assert first[NAMES.index("pick_near")] == pytest.approx(0.75)
    assert first[NAMES.index("pick_far")] == pytest.approx(0.25)
    mask = np.array([name != "pick_near" for name in NAMES])
    assert agent.action_distribution((), mask)[NAMES.index("pick_far")] == pytest.approx(1.0)
    # A completed demonstration that starts a longer one continues it (end mass dropped).
    nested = ReplayAgent([NEAR_LEFT[:2], NEAR_LEFT], NAMES)
    assert nested.model.distribution(_indices(NEAR_LEFT[:2]))[1] == pytest.approx(0.5)
    got = nested.action_distribution(_indices(NEAR_LEFT[:2]))
    assert got[NAMES.index("place_left")] == pytest.approx(1.0)


def test_sampling_follows_the_counts():
    # 3 of 4 demonstrations start with pick_near; 4000 draws, tolerance 4 sigma (~0.027), seed 3.
    agent = ReplayAgent([NEAR_LEFT] * 3 + [FAR_LEFT], NAMES, rng=np.random.default_rng(3))
    actions, _ = agent.predict(np.zeros((4000, 2)), None, np.ones(4000, dtype=bool))
    assert abs(np.mean(actions == NAMES.index("pick_near")) - 0.75) < 0.027


def test_off_the_tree_falls_back_uniformly_over_the_mask_and_restarts():
    agent = ReplayAgent([NEAR_LEFT, FAR_LEFT], NAMES, rng=np.random.default_rng(0))
    off = _indices(("pick_near", "open"))  # no demonstration goes this way
    mask = np.array([name in ("home", "open", "close") for name in NAMES])
    np.testing.assert_allclose(agent.action_distribution(off, mask), mask / 3)
    state = (SequenceState(history=off, sentence=off),)
    action, state = agent.predict(np.zeros(2), state, np.array([False]), True, mask)
    assert NAMES[int(action)] == "home"  # the lowest index of the uniform fallback
    assert state[0].fallback_steps == 1 and state[0].sentence == ()
    assert state[0].history == off + (int(action),)
    action, state = agent.predict(np.zeros(2), state, np.array([False]), True)
    assert NAMES[int(action)] == "pick_near"  # from the root again (a tie: the lowest index)


def test_a_completed_demonstration_is_followed_by_a_new_one():
    agent = ReplayAgent([FAR_LEFT], NAMES)
    done = _indices(FAR_LEFT)
    action, state = agent.predict(
        np.zeros(2), (SequenceState(done, done),), np.array([False]), True
    )
    assert NAMES[int(action)] == "pick_far" and state[0].sentence == (int(action),)
    assert state[0].fallback_steps == 0


def test_never_picks_a_masked_action():
    rng = np.random.default_rng(7)
    agent = ReplayAgent([NEAR_LEFT, FAR_LEFT, NEAR_RIGHT], NAMES, rng=np.random.default_rng(8))
    state, fallbacks = None, 0
    for step in range(1000):
        mask = rng.random(len(NAMES)) < 0.5
        mask[rng.integers(len(NAMES))] = True
        action, state = agent.predict(np.zeros(2), state, np.array([step % 5 == 0]), False, mask)
        assert mask[int(action)]
        fallbacks += state[0].fallback_steps
    assert fallbacks > 0


def test_language_is_the_demonstrations_with_their_frequencies():
    agent = ReplayAgent([NEAR_LEFT] * 3 + [FAR_LEFT, NEAR_LEFT[:2]], NAMES)
    assert agent.language(5) == pytest.approx({NEAR_LEFT: 0.6, FAR_LEFT: 0.2, NEAR_LEFT[:2]: 0.2})
    assert agent.language(4) == pytest.approx({NEAR_LEFT[:2]: 0.2})


@pytest.mark.parametrize("env_id", [TTT, TOOLBOX])
def test_replays_demonstrations_in_the_env(env_id, languages, masked_episode):
    env = gym.make(env_id)
    demos = sorted(languages[env_id])
    agent = build_replay(demos, env, seed=0)
    names = env.unwrapped.primitive_names
    for seed in range(6):
        state, info = masked_episode(agent, env, seed)
        assert info["is_success"]
        executed = tuple(names[a] for a in state.history)
        assert any(demo[: len(executed)] == executed for demo in demos)


def test_save_load_round_trip(tmp_path):
    agent = ReplayAgent([NEAR_LEFT] * 2 + [FAR_LEFT], NAMES, use_masks=False)
    agent.save(tmp_path / "replay")
    assert (tmp_path / "replay" / "demonstrations.demos").read_text().splitlines() == [
        " ".join(NEAR_LEFT),
        " ".join(NEAR_LEFT),
        " ".join(FAR_LEFT),
    ]
    loaded = ReplayAgent.load(tmp_path / "replay")
    assert loaded.demonstrations == agent.demonstrations
    assert (loaded.primitive_names, loaded.uses_masks) == (NAMES, False)
    assert loaded.language(10) == agent.language(10)


def test_load_rejects_other_files(tmp_path):
    from agents.ngram import NGramAgent

    NGramAgent([NEAR_LEFT], NAMES).save(tmp_path / "ngram")
    with pytest.raises(AgentError, match="not a mpgrammar.replay_agent"):
        ReplayAgent.load(tmp_path / "ngram")
    with pytest.raises(AgentError, match="cannot read"):
        ReplayAgent.load(tmp_path / "missing")


def test_unknown_primitive_names_the_demonstration():
    with pytest.raises(AgentError, match="demonstration 2: unknown primitive 'pik_near'"):
        ReplayAgent([NEAR_LEFT, ("pik_near", "close")], NAMES)
    with pytest.raises(AgentError, match="no demonstrations"):
        ReplayAgent([], NAMES)
