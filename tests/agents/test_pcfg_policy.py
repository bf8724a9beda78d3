"""PCFGPolicy: its distribution is the grammar's prefix distribution; greedy turns; masks."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from agents.pcfg_policy import PCFGPolicy, PCFGState
from grammar.model import Grammar
from grammar.sampling import sample

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"
TOOLBOX = "MPGrammarTest/SymbolicToolbox-v0"
NAMES = ("pick_near", "pick_far", "place_left", "place_right", "home", "close", "open")


def _prefixes(grammar: Grammar, rng: np.random.Generator, n: int) -> set[tuple[str, ...]]:
    prefixes: set[tuple[str, ...]] = set()
    for _ in range(n):
        sentence = sample(grammar, rng)
        prefixes.update(sentence[:k] for k in range(len(sentence)))
    return prefixes


@pytest.mark.parametrize("grammar_name", ["tictactoe_grammar", "toolbox_grammar"])
def test_distribution_equals_grammar_prefix_distribution(grammar_name, request, oracle):
    grammar = request.getfixturevalue(grammar_name)
    names = tuple(sorted(grammar.terminals))
    policy = PCFGPolicy(grammar, names, rng=np.random.default_rng(0))
    for prefix in sorted(_prefixes(grammar, np.random.default_rng(1), 20)):
        expected = oracle(grammar, prefix)
        assert "<end>" not in expected or expected["<end>"] == 0.0  # no prefix here is a sentence
        got = policy.action_distribution([names.index(s) for s in prefix])
        want = np.array([expected.get(name, 0.0) for name in names])
        np.testing.assert_allclose(got, want, atol=1e-9, err_msg=str(prefix))


def test_distribution_is_renormalised_under_a_mask(tictactoe_grammar, oracle):
    policy = PCFGPolicy(tictactoe_grammar, NAMES)
    prefix = ("pick_far", "close")
    mask = np.array([name != "place_left" for name in NAMES])
    got = policy.action_distribution([NAMES.index(s) for s in prefix], mask)
    expected = oracle(tictactoe_grammar, prefix)
    assert expected["place_left"] > 0.0
    assert got[NAMES.index("place_right")] == pytest.approx(1.0)
    assert got[NAMES.index("place_left")] == 0.0


@pytest.mark.parametrize("use_masks", [True, False])
def test_greedy_fig4b_executes_a_valid_turn(tictactoe_grammar, languages, use_masks):
    env = gym.make(TTT)
    policy = PCFGPolicy(tictactoe_grammar, env.unwrapped.primitive_names, use_masks=use_masks)
    obs, _ = env.reset(seed=0)
    state, start, done, sequence, info = None, True, False, [], {}
    while not done:
        masks = env.unwrapped.action_masks()
        action, state = policy.predict(obs, state, np.array([start]), True, masks)
        start = False
        obs, _, terminated, truncated, info = env.step(int(action))
        sequence.append(info["primitive"])
        done = terminated or truncated
    assert info["is_success"]
    # Greedy: the most probable primitive each step (pick_far 0.6, then place_right 0.53).
    assert tuple(sequence) == ("pick_far", "close", "place_right", "open", "home")
    assert tuple(sequence) in languages[TTT]
    assert state[0].history == tuple(NAMES.index(s) for s in sequence)


def test_never_picks_a_masked_action(tictactoe_grammar):
    rng = np.random.default_rng(7)  # random masks, some excluding the grammar's whole support
    policy = PCFGPolicy(tictactoe_grammar, NAMES, rng=np.random.default_rng(8))
    state = None
    fallbacks = 0
    for step in range(2000):
        mask = rng.random(len(NAMES)) < 0.4
        if not mask.any():
            mask[rng.integers(len(NAMES))] = True
        start = np.array([step % 5 == 0])
        action, state = policy.predict(np.zeros(3), state, start, bool(step % 2), mask)
        assert mask[int(action)], (step, mask, int(action))
        fallbacks = state[0].fallback_steps
    assert fallbacks > 0  # the fallback path was exercised too


def test_sampling_follows_the_production_probabilities(tictactoe_grammar):
    # pick_far has probability 0.6 at the first step; 4000 draws, tolerance 4 sigma (~0.031).
    policy = PCFGPolicy(tictactoe_grammar, NAMES, rng=np.random.default_rng(3))
    obs = np.zeros((4000, 3))
    actions, _ = policy.predict(obs, None, np.ones(4000, dtype=bool))
    assert actions.shape == (4000,)
    frequency = np.mean(actions == NAMES.index("pick_far"))
    assert abs(frequency - 0.6) < 0.031


def test_episode_start_resets_the_history(tictactoe_grammar):
    policy = PCFGPolicy(tictactoe_grammar, NAMES)
    _, state = policy.predict(np.zeros(3), None, np.array([True]), True)
    _, state = policy.predict(np.zeros(3), state, np.array([False]), True)
    assert len(state[0].history) == 2
    action, state = policy.predict(np.zeros(3), state, np.array([True]), True)
    assert state[0].history == (int(action),)
    assert NAMES[int(action)] == "pick_far"


def test_complete_sentence_starts_a_new_one(tictactoe_grammar):
    policy = PCFGPolicy(tictactoe_grammar, NAMES)
    turn = tuple(NAMES.index(s) for s in ("pick_near", "close", "place_left", "open", "home"))
    state = (PCFGState(history=turn, sentence=turn),)
    action, state = policy.predict(np.zeros(3), state, np.array([False]), True)
    assert NAMES[int(action)] == "pick_far"
    assert state[0].sentence == (int(action),) and state[0].fallback_steps == 0


def test_open_loop_executes_one_sampled_sentence(toolbox_grammar, languages):
    env = gym.make(TOOLBOX)
    policy = PCFGPolicy(
        toolbox_grammar,
        env.unwrapped.primitive_names,
        mode="open-loop",
        rng=np.random.default_rng(5),
    )
    seen = set()
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        state, start, done, sequence, info = None, True, False, [], {}
        while not done:
            action, state = policy.predict(obs, state, np.array([start]))
            start = False
            obs, _, terminated, truncated, info = env.step(int(action))
            sequence.append(info["primitive"])
            done = terminated or truncated
        assert info["is_success"]
        plan = tuple(sequence) + tuple(env.unwrapped.primitive_names[a] for a in state[0].plan)
        assert plan in languages[TOOLBOX]
        seen.add(plan)
    assert len(seen) >= 2  # sampled, not always the same sentence (seeded)


def test_save_load_round_trip(tmp_path, toolbox_grammar):
    names = tuple(sorted(toolbox_grammar.terminals))
    policy = PCFGPolicy(toolbox_grammar, names, use_masks=False, mode="open-loop")
    policy.save(tmp_path / "policy")
    loaded = PCFGPolicy.load(tmp_path / "policy", rng=np.random.default_rng(0))
    assert loaded.grammar == toolbox_grammar
    assert (loaded.primitive_names, loaded.use_masks, loaded.mode) == (names, False, "open-loop")
    assert (tmp_path / "policy" / "grammar.pcfg").read_text().startswith("START ->")


def test_unknown_terminal_is_rejected(tictactoe_grammar):
    from agents.errors import AgentError

    with pytest.raises(AgentError, match="place_left"):
        PCFGPolicy(tictactoe_grammar, tuple(n for n in NAMES if n != "place_left"))


def test_fallback_is_uniform_over_the_mask_and_replans(tictactoe_grammar):
    policy = PCFGPolicy(tictactoe_grammar, NAMES, rng=np.random.default_rng(0))
    prefix = tuple(NAMES.index(s) for s in ("pick_far", "close"))  # the grasp "slipped":
    mask = np.array([name in ("open", "home") for name in NAMES])  # no place_* is feasible
    np.testing.assert_allclose(policy.action_distribution(prefix, mask), mask / 2)
    state = (PCFGState(history=prefix, sentence=prefix),)
    action, state = policy.predict(np.zeros(3), state, np.array([False]), True, mask)
    assert NAMES[int(action)] == "home" and state[0].fallback_steps == 1  # lowest index
    assert state[0].sentence == ()  # the next primitive begins a new turn
    action, state = policy.predict(np.zeros(3), state, np.array([False]), True)
    assert NAMES[int(action)] == "pick_far"
