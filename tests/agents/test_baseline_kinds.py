"""The baselines' ``build(request)`` / ``load(path, rng)`` in the shape of ``agents.registry``."""

from __future__ import annotations

import numpy as np
import pytest

from agents import alergia, bc, beam, ngram, replay
from agents.registry import BuildRequest
from agents.saved import saved_kind
from envs.errors import EnvError

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"
NAMES = ("pick_near", "pick_far", "place_left", "place_right", "home", "close", "open")


@pytest.mark.parametrize(
    ("kind", "module", "env_id"),
    [
        ("replay", replay, TTT),
        ("ngram", ngram, TTT),
        ("ngram3", ngram, TTT),
        ("alergia", alergia, TTT),
        ("bc", bc, TTT),
        ("beam", beam, "MPGrammar/TicTacToeTurn-v0"),  # the beam reads the task's settings
    ],
)
def test_build_saves_and_load_reads_it_back(kind, module, env_id, tmp_path, languages):
    demos = tuple(sorted(languages[TTT])) * 2
    request = BuildRequest(kind, "tictactoe", env_id, 0, tmp_path, NAMES, demos)
    built = module.build(request)
    assert built.demonstrations == 8 and built.wall_clock_s > 0.0
    # Only BC steps the env (to collect its observations): 8 turns of 5 primitives.
    assert (built.env_steps, built.physics_steps) == ((40, 4000) if kind == "bc" else (0, 0))
    assert saved_kind(tmp_path / "agent") == kind
    loaded = module.load(tmp_path / "agent", np.random.default_rng(0))
    obs = np.zeros((1, 11))
    want, _ = built.agent.predict(obs, deterministic=True)
    got, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(got, want)
    if kind != "bc":
        assert loaded.language(10) == pytest.approx(built.agent.language(10))


def test_beam_needs_a_registered_task(tmp_path):
    with pytest.raises(EnvError, match="unknown task 'chess'"):
        beam.build(BuildRequest("beam", "chess", TTT, 0, tmp_path, NAMES, (("home",),)))
