"""GrammarMaskWrapper never lets an action outside the grammar's support through."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from agents.grammar_mask import GrammarMaskWrapper
from grammar.model import Grammar
from grammar.text import parse_grammar

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"
TOOLBOX = "MPGrammarTest/SymbolicToolbox-v0"


def _run_masked_random(env: GrammarMaskWrapper, oracle, episodes: int, seed: int) -> int:
    """Random masked actions; checks every mask against the oracle. Returns fallback steps."""
    rng = np.random.default_rng(seed)
    names = env.unwrapped.primitive_names
    fallbacks = 0
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        sentence: tuple[str, ...] = ()
        done = False
        while not done:
            mask = env.action_masks()
            support = oracle(env.grammar, sentence)
            if support.get("<end>", 0.0) == 1.0:
                sentence, support = (), oracle(env.grammar, ())
            allowed = {names[i] for i in np.flatnonzero(mask)}
            assert allowed, sentence
            assert all(support.get(name, 0.0) > 0.0 for name in allowed), (sentence, allowed)
            action = int(rng.choice(np.flatnonzero(mask)))
            _, _, terminated, truncated, info = env.step(action)
            assert info["in_grammar"]
            fallbacks += info["grammar_mask_fallback"]
            sentence += (names[action],)
            done = terminated or truncated
    return fallbacks


def test_mask_is_within_the_grammar_support_tictactoe(tictactoe_grammar, oracle):
    env = GrammarMaskWrapper(gym.make(TTT), tictactoe_grammar)
    assert _run_masked_random(env, oracle, 30, 0) == 0


def test_mask_is_within_the_grammar_support_toolbox(toolbox_grammar, oracle):
    env = GrammarMaskWrapper(gym.make(TOOLBOX), toolbox_grammar)
    assert _run_masked_random(env, oracle, 10, 0) == 0


def test_mask_keeps_the_grammar_when_feasibility_disagrees(oracle):
    # This grammar asks for `close` twice in a row; the env calls the second close infeasible.
    grammar: Grammar = parse_grammar("START -> pick_near close close place_left open home")
    env = GrammarMaskWrapper(gym.make(TTT), grammar)
    fallbacks = _run_masked_random(env, oracle, 3, 1)
    assert fallbacks == 3  # one per episode, and the mask still held only `close`


def test_mask_and_feasibility(tictactoe_grammar):
    env = GrammarMaskWrapper(gym.make(TTT), tictactoe_grammar)
    names = env.unwrapped.primitive_names
    env.reset(seed=0)
    assert {names[i] for i in np.flatnonzero(env.action_masks())} == {"pick_near", "pick_far"}
    env.step(names.index("pick_near"))
    assert {names[i] for i in np.flatnonzero(env.action_masks())} == {"close"}
    env.reset(seed=1)  # the history is reset with the env
    assert {names[i] for i in np.flatnonzero(env.action_masks())} == {"pick_near", "pick_far"}


def test_off_grammar_action_falls_back_to_feasibility(tictactoe_grammar):
    env = GrammarMaskWrapper(gym.make(TTT), tictactoe_grammar)
    names = env.unwrapped.primitive_names
    env.reset(seed=0)
    _, _, _, _, info = env.step(names.index("home"))  # outside the grammar's support
    assert not info["in_grammar"]
    np.testing.assert_array_equal(env.action_masks(), env.unwrapped.action_masks())
