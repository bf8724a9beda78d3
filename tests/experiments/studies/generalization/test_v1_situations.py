"""``experiments.studies.generalization.v1_situations``: the exact model-guided success of a
sequence model over v1's situations, checked by hand on small languages."""

import pytest

from agents.demonstration_policy import PrefixCountModel
from envs.tictactoe.logic import PRIMITIVES_V1, turn, valid_turns_v1
from experiments.studies.generalization.v1_situations import model_guided_success, situations


def test_the_situations_are_a_distribution():
    listed = list(situations())
    assert sum(w for _, _, w in listed) == pytest.approx(1.0)
    assert len(listed) == 3 * (1 + 9 + 36 + 84 + 126 + 126 + 84)  # subsets x taken sets of 0-6


def _model(turns):
    return PrefixCountModel(turns, PRIMITIVES_V1, context_length=None)


def test_model_guided_success_of_small_languages():
    # one turn: its source stocked (2/3) and its cell free (1 - E[taken]/9 = 2/3)
    assert model_guided_success(_model([turn("far", "cell8")])) == pytest.approx(4 / 9)
    # every valid turn: every situation has a stocked source and a free cell
    assert model_guided_success(_model(valid_turns_v1())) == pytest.approx(1.0)
    # both picks, one cell each, weights 3:1; with both stocked the policy commits to a pick
    # first (p = 3/4 far), so success is 2/3 there, as with one stocked source
    model = _model([turn("far", "cell0")] * 3 + [turn("near", "cell1")])
    assert model_guided_success(model) == pytest.approx(2 / 3)
