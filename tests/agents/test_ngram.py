"""The n-gram agent: a masked Markov chain over primitives, probabilities computed by hand."""

from __future__ import annotations

import json
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

from agents.errors import AgentError
from agents.ngram import NGramAgent, build_ngram
from agents.registry import load_saved_agent
from agents.sequence_policy import SequenceState

TOOLBOX = "MPGrammarTest/SymbolicToolbox-v0"
NAMES = ("pick_near", "pick_far", "place_left", "place_right", "home", "close", "open")
NEAR_LEFT = ("pick_near", "close", "place_left", "open", "home")
NEAR_RIGHT = ("pick_near", "close", "place_right", "open", "home")
FAR_LEFT = ("pick_far", "close", "place_left", "open", "home")
FAR_RIGHT = ("pick_far", "close", "place_right", "open", "home")
DEMOS = [NEAR_LEFT, NEAR_RIGHT, FAR_LEFT]


def _indices(names):
    return tuple(NAMES.index(n) for n in names)


def test_bigram_transitions_by_hand():
    agent = NGramAgent(DEMOS, NAMES)
    first, end = agent.model.distribution(())
    assert end == 0.0
    assert first[NAMES.index("pick_near")] == pytest.approx(2 / 3)
    assert first[NAMES.index("pick_far")] == pytest.approx(1 / 3)
    # Only the previous primitive matters: close was followed by place_left twice, right once.
    for prefix in (("pick_near", "close"), ("pick_far", "close")):
        probs, _ = agent.model.distribution(_indices(prefix))
        assert probs[NAMES.index("place_left")] == pytest.approx(2 / 3)
        assert probs[NAMES.index("place_right")] == pytest.approx(1 / 3)
    probs, end = agent.model.distribution(_indices(NEAR_LEFT))
    assert end == pytest.approx(1.0) and probs.sum() == 0.0


def test_bigram_language_generalises_to_the_undemonstrated_turn():
    agent = NGramAgent(DEMOS, NAMES)
    assert agent.language(5) == pytest.approx(
        {NEAR_LEFT: 4 / 9, NEAR_RIGHT: 2 / 9, FAR_LEFT: 2 / 9, FAR_RIGHT: 1 / 9}
    )


def test_trigram_language_is_the_demonstrations():
    # Context (pick_far, close) was followed by place_left only; (pick_near, close) by both.
    agent = NGramAgent(DEMOS, NAMES, order=3)
    assert agent.language(10) == pytest.approx(
        {NEAR_LEFT: 1 / 3, NEAR_RIGHT: 1 / 3, FAR_LEFT: 1 / 3}
    )


def test_unigram_ignores_the_history():
    # 15 primitives and 3 ends: P(close) = 3/18 whatever came before, P(end) = 3/18.
    agent = NGramAgent(DEMOS, NAMES, order=1)
    for prefix in ((), ("home",), NEAR_LEFT):
        probs, end = agent.model.distribution(_indices(prefix))
        assert probs[NAMES.index("close")] == pytest.approx(3 / 18)
        assert probs[NAMES.index("pick_far")] == pytest.approx(1 / 18)
        assert end == pytest.approx(3 / 18)
    language = agent.language(2)
    assert language[("close",)] == pytest.approx(3 / 18 * 3 / 18)
    assert language[("home", "open")] == pytest.approx(3 / 18 * 3 / 18 * 3 / 18)


def test_toolbox_bigram_has_a_cycle(languages):
    # After home: 21 of 24 demonstrated homes are followed by a take_*, 3 by the end; the
    # one-board sentence has probability P(take_board | start) * P(end | home) = 2/3 * 1/8.
    env = gym.make(TOOLBOX)
    agent = build_ngram(sorted(languages[TOOLBOX]), env, seed=0)
    language = agent.language(40)
    one_board = ("take_board", "close_board", "give_board", "open_board", "home")
    assert language[one_board] == pytest.approx(2 / 3 * 1 / 8)
    assert set(languages[TOOLBOX]) < set(language)  # more than the demonstrated orders
    assert len(language) == 2 + 4 + 8 + 16 + 32 + 64 + 128 + 256  # every item order, <= 8
    assert 0.0 < 1.0 - sum(language.values()) < 1.0  # longer sentences hold the rest


def test_mask_renormalises_and_the_fallback_restarts_the_chain():
    agent = NGramAgent(DEMOS, NAMES, rng=np.random.default_rng(0))
    prefix = _indices(("pick_far", "close"))
    mask = np.array([name != "place_left" for name in NAMES])
    got = agent.action_distribution(prefix, mask)
    assert got[NAMES.index("place_right")] == pytest.approx(1.0)
    slipped = np.array([name in ("home", "open") for name in NAMES])
    np.testing.assert_allclose(agent.action_distribution(prefix, slipped), slipped / 2)
    state = (SequenceState(prefix, prefix),)
    action, state = agent.predict(np.zeros(2), state, np.array([False]), True, slipped)
    assert NAMES[int(action)] == "home" and state[0].fallback_steps == 1
    action, state = agent.predict(np.zeros(2), state, np.array([False]), True)
    assert NAMES[int(action)] == "pick_near"  # the chain starts again from <s>


def test_never_picks_a_masked_action():
    rng = np.random.default_rng(11)
    agent = NGramAgent(DEMOS, NAMES, rng=np.random.default_rng(12))
    state = None
    for step in range(1000):
        mask = rng.random(len(NAMES)) < 0.5
        mask[rng.integers(len(NAMES))] = True
        action, state = agent.predict(np.zeros(2), state, np.array([step % 7 == 0]), False, mask)
        assert mask[int(action)]


def test_save_load_round_trip(tmp_path):
    agent = NGramAgent(DEMOS, NAMES, order=3)
    agent.save(tmp_path / "ngram")
    loaded = NGramAgent.load(tmp_path / "ngram", rng=np.random.default_rng(0))
    assert loaded.order == 3 and loaded.demonstrations == agent.demonstrations
    assert loaded.language(10) == agent.language(10)


@pytest.mark.parametrize("order", [0, -1, 2.5])
def test_bad_order_is_rejected(order):
    with pytest.raises(AgentError, match="order"):
        NGramAgent(DEMOS, NAMES, order=order)


# --- the two kinds of the registry: ngram (order 2) and ngram3 (order 3) ---------------------


def _built(kind, tmp_path, demos):
    from agents import ngram
    from agents.registry import BuildRequest

    request = BuildRequest(kind, "tictactoe", "MPGrammarTest/SymbolicTicTacToe-v0", 0, tmp_path)
    return ngram.build(replace(request, primitive_names=NAMES, demonstrations=tuple(demos)))


def test_the_ngram3_kind_is_the_trigram_counted_by_hand(tmp_path):
    # FAR_LEFT twice: after (pick_far, close) place_left 2 of 2, after (pick_near, close) 1 of 2;
    # the bigram's P(place_left | close) would be 3/4 after either.
    built = _built("ngram3", tmp_path, DEMOS + [FAR_LEFT])
    agent = built.agent
    assert (agent.order, agent.kind, built.demonstrations) == (3, "ngram3", 4)
    first, _ = agent.model.distribution(())
    assert first[NAMES.index("pick_near")] == pytest.approx(2 / 4)
    near, _ = agent.model.distribution(_indices(("pick_near", "close")))
    far, _ = agent.model.distribution(_indices(("pick_far", "close")))
    assert near[NAMES.index("place_left")] == pytest.approx(1 / 2)
    assert near[NAMES.index("place_right")] == pytest.approx(1 / 2)
    assert far[NAMES.index("place_left")] == pytest.approx(1.0)
    probs, end = agent.model.distribution(_indices(FAR_LEFT))
    assert end == pytest.approx(1.0) and probs.sum() == 0.0
    meta = json.loads((tmp_path / "agent" / "agent.json").read_text())
    assert (meta["agent"], meta["order"], meta["version"]) == ("ngram3", 3, 1)
    loaded = load_saved_agent(tmp_path / "agent")
    assert (loaded.kind, loaded.order) == ("ngram3", 3)
    assert loaded.language(10) == pytest.approx(
        {NEAR_LEFT: 1 / 4, NEAR_RIGHT: 1 / 4, FAR_LEFT: 1 / 2}
    )


def test_the_ngram_kind_is_the_bigram_in_its_old_format(tmp_path):
    built = _built("ngram", tmp_path, DEMOS)
    assert (built.agent.order, built.agent.kind) == (2, "ngram")
    assert built.agent.language(10) == pytest.approx(NGramAgent(DEMOS, NAMES).language(10))
    meta = json.loads((tmp_path / "agent" / "agent.json").read_text())
    assert meta == {
        "format": "mpgrammar.ngram_agent",
        "version": 1,
        "agent": "ngram",
        "demonstrations": "demonstrations.demos",
        "primitive_names": list(NAMES),
        "use_masks": True,
        "order": 2,
    }


def test_an_agent_saved_before_ngram3_loads_unchanged(tmp_path):
    # agent.json exactly as the n-gram agent wrote it before the ngram3 kind (same v1 format).
    directory = tmp_path / "old"
    directory.mkdir()
    (directory / "demonstrations.demos").write_text("\n".join(" ".join(d) for d in DEMOS) + "\n")
    meta = {
        "format": "mpgrammar.ngram_agent",
        "version": 1,
        "agent": "ngram",
        "demonstrations": "demonstrations.demos",
        "primitive_names": list(NAMES),
        "use_masks": False,
        "order": 3,
    }
    (directory / "agent.json").write_text(json.dumps(meta, indent=2) + "\n")
    loaded = load_saved_agent(directory)
    assert (loaded.kind, loaded.order, loaded.uses_masks) == ("ngram", 3, False)
    assert loaded.language(10) == pytest.approx(NGramAgent(DEMOS, NAMES, order=3).language(10))


def test_both_orders_are_kinds_of_the_one_table():
    from agents.registry import AGENT_KINDS

    bigram, trigram = AGENT_KINDS["ngram"], AGENT_KINDS["ngram3"]
    assert (dict(bigram.options), dict(trigram.options)) == ({"order": 2}, {"order": 3})
    assert bigram.build == trigram.build and bigram.load == trigram.load
