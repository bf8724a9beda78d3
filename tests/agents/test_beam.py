"""The beam-search grammar as a policy: built from demonstrations, saved as kind ``beam``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from agents.beam import beam_settings, build_beam
from agents.errors import AgentError
from agents.evaluation import evaluate_agent
from agents.pcfg_policy import PCFGPolicy
from grammar.beam import beam_search

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"


def test_is_the_beam_search_grammar_and_acts_with_it(languages):
    env = gym.make(TTT)
    demos = [sorted(languages[TTT])[i % 4] for i in range(16)]
    settings = beam_settings("tictactoe", 0)
    policy = build_beam(demos, env, seed=0, settings=settings)
    assert policy.kind == "beam"
    assert policy.grammar == beam_search(demos, settings).grammar
    # The paper's tic-tac-toe settings: the beam's grammar generates exactly the four turns.
    assert policy.language(10) == pytest.approx({turn: 0.25 for turn in languages[TTT]})
    result = evaluate_agent(policy, env, 10, seed=0, language=languages[TTT])
    assert result.success_rate == 1.0


def test_save_load_keeps_the_kind(tmp_path, languages):
    env = gym.make(TTT)
    policy = build_beam(sorted(languages[TTT]), env, 0, beam_settings("tictactoe", 0))
    policy.save(tmp_path / "beam")
    loaded = PCFGPolicy.load(tmp_path / "beam", rng=np.random.default_rng(0))
    assert loaded.kind == "beam" and loaded.grammar == policy.grammar


def test_needs_settings_for_an_env_without_paper_settings(languages):
    with pytest.raises(AgentError, match="no induction settings"):
        build_beam(sorted(languages[TTT]), gym.make(TTT), 0)
