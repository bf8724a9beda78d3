"""Recording kitchen demonstrations and learning the library (``mpgrammar demos kitchen``)."""

from __future__ import annotations

import numpy as np
import pytest

from envs.errors import EnvError
from envs.kitchen.logic import subtask_primitives
from envs.kitchen.recording import record_demonstration, record_demonstrations
from envs.kitchen.scene import KitchenScene
from envs.recording import load_trajectories
from experiments.cli import main
from grammar.demos import read_demos
from primitives.library import PrimitiveLibrary


@pytest.mark.slow
def test_one_demonstration_is_feasible_labelled_and_succeeds() -> None:
    run = record_demonstration(KitchenScene(), ("light switch",), np.random.default_rng(0))
    assert run.success and run.infeasible == () and "light switch" in run.completed
    demo = run.demonstration
    assert demo.labels == subtask_primitives("light switch")
    assert demo.states.shape == (demo.boundaries[-1] + 1, 8) and demo.boundaries[0] == 0
    segments = demo.segments()
    assert [label for label, _ in segments] == list(demo.labels)
    close = dict(segments)["close"]  # the hand primitive ramps the commanded opening
    assert close.gripper[0] == pytest.approx(0.08) and close.gripper[-1] == pytest.approx(0.0)


@pytest.mark.slow
def test_demos_command_writes_the_kitchen_files(tmp_path, capsys) -> None:
    assert main(["demos", "kitchen", "--n", "1", "--seed", "2", "--out", str(tmp_path)]) == 0
    (sequence,) = read_demos(tmp_path / "kitchen.demos")
    assert len(sequence) == 20
    task, demos = load_trajectories(tmp_path / "kitchen_trajectories.npz")
    assert task == "kitchen" and demos[0].labels == sequence
    library = PrimitiveLibrary.load(tmp_path / "kitchen_library.npz")
    assert set(library.names) == set(sequence)
    # The library records what its recording cost (compare charges it to every agent).
    recording = library.recording
    assert recording["demonstrations"] == 1 and recording["sequences"] == [list(sequence)]
    assert recording["physics_steps"] >= (len(demos[0].states) - 1) * 40
    assert "[1/1]" in capsys.readouterr().err


def test_bad_arguments() -> None:
    with pytest.raises(EnvError, match="--n must be at least 1"):
        record_demonstrations(0, 0)
    with pytest.raises(EnvError, match="--seed"):
        record_demonstrations(1, -1)
