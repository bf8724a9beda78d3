"""Bad constructor arguments of the task envs are user errors, raised before any physics."""

from __future__ import annotations

import gymnasium as gym
import pytest

import envs  # noqa: F401  (registers the tasks)
from envs.errors import EnvError

TTT = "MPGrammar/TicTacToeTurn-v0"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"max_primitives": -1}, "max_primitives must be a positive integer, got -1"),
        ({"max_primitives": 0}, "max_primitives must be a positive integer, got 0"),
        ({"max_primitives": 2.5}, "max_primitives must be a positive integer, got 2.5"),
        ({"width": 0}, "width must be a positive integer"),
        ({"height": -3}, "height must be a positive integer"),
        ({"camera": "nope"}, r"unknown camera 'nope' \(choose from overview, closeup\)"),
    ],
)
def test_bad_arguments_are_named(kwargs, message):
    with pytest.raises(EnvError, match=message):
        gym.make(TTT, **kwargs)


def test_good_arguments_are_kept():
    env = gym.make(TTT, max_primitives=3, camera="closeup", width=64, height=48)
    assert env.unwrapped.max_primitives == 3
