"""Replaying each demonstrated task sequence with the shipped learned ProMPs succeeds in physics.

Each primitive's ProMP is conditioned on the current state (and on its demonstrated end
distribution) and tracked by the position actuators (``envs.executor``). Requirement: >= 95 %
of 20 seeded trials (seeds 0..19, objects jittered by the scene's reset) per sequence, i.e. at
most one failure in 20.
"""

import numpy as np
import pytest

from envs.executor import PrimitiveExecutor
from envs.registry import get_task, make_scene
from primitives.library import PrimitiveLibrary

TRIALS = 20


def _outcome_ok(scene, sequence):
    if scene.task == "tictactoe":
        stone = "stone_" + sequence[0].removeprefix("pick_")
        cell = sequence[2].removeprefix("place_")
        return scene.stones_in_cell(cell) == [stone] and not scene.is_grasped(stone)
    order = [name.removeprefix("give_") for name in sequence if name.startswith("give_")]
    return scene.handed == order


def _success_rate(task, sequence):
    library = PrimitiveLibrary.load(get_task(task).library_path)
    scene = make_scene(task)
    executor = PrimitiveExecutor(scene, library)
    successes = 0
    for seed in range(TRIALS):
        scene.reset(np.random.default_rng(seed))
        for name in sequence:
            executor.execute(name)
        assert sum(w.number for w in scene.data.warning) == 0
        successes += _outcome_ok(scene, sequence)
    return successes / TRIALS


@pytest.mark.slow
@pytest.mark.parametrize(
    ("task", "sequence"),
    [(task, seq) for task in ("tictactoe", "toolbox") for seq in get_task(task).demonstrations],
    ids=lambda value: value if isinstance(value, str) else "-".join(value[:3]),
)
def test_replayed_sequence_succeeds_in_95_percent_of_20_seeds(task, sequence):
    assert _success_rate(task, sequence) >= 0.95
