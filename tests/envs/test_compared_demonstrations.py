"""What the studies' agents learn from and are charged: the shipped libraries keep their
recording's cost, and each task's compared demonstrations (the library's first recordings, or a
shipped pool recorded in random situations) with their physics steps."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from envs.errors import EnvError
from envs.recording import Demonstration, physics_steps_since_reset, recording_summary
from envs.registry import format_recorded_demos, get_task, read_recorded_demos
from primitives.library import PrimitiveLibrary


def test_a_library_keeps_its_recording(tmp_path):
    library = PrimitiveLibrary.load(get_task("tictactoe").library_path)
    recording = {"demonstrations": 2, "physics_steps": 7, "physics_steps_per_demonstration": [3, 4]}
    replace(library, recording=recording).save(tmp_path / "with.npz")
    assert PrimitiveLibrary.load(tmp_path / "with.npz").recording == recording
    replace(library, recording={}).save(tmp_path / "without.npz")
    assert PrimitiveLibrary.load(tmp_path / "without.npz").recording == {}


def test_recording_summary_adds_the_demonstrations_physics():
    demos = [
        Demonstration(("a", "b"), np.zeros((3, 8)), np.array([0, 1, 2]), 0.02, physics_steps=n)
        for n in (10, 25)
    ]
    summary = recording_summary(demos, seed=3)
    assert summary["demonstrations"] == 2 and summary["physics_steps"] == 35
    assert summary["physics_steps_per_demonstration"] == [10, 25]
    assert summary["sequences"] == [["a", "b"], ["a", "b"]] and summary["seed"] == 3


def test_physics_steps_since_reset_is_time_over_timestep():
    model = SimpleNamespace(opt=SimpleNamespace(timestep=0.004))
    assert physics_steps_since_reset(model, SimpleNamespace(time=0.0)) == 0
    assert physics_steps_since_reset(model, SimpleNamespace(time=1.2)) == 300


def test_a_recorded_demonstration_counts_its_physics():
    from envs.recording import record_demonstrations

    (demo,) = record_demonstrations("tictactoe", 1, seed=0)
    from envs.executor import CONTROL_STEPS

    # At least the control updates it recorded (a discarded attempt would add more).
    assert demo.physics_steps >= (len(demo.states) - 1) * CONTROL_STEPS > 0


@pytest.mark.parametrize("task", ["tictactoe", "toolbox", "kitchen", "tictactoe-v1", "toolbox-v1"])
def test_the_shipped_libraries_record_their_recording(task):
    spec = get_task(task)
    recording = PrimitiveLibrary.load(spec.library_path).recording
    per_demo = recording["physics_steps_per_demonstration"]
    assert len(per_demo) == recording["demonstrations"] == len(recording["sequences"])
    assert sum(per_demo) == recording["physics_steps"] > 0
    assert spec.library_recording() == (recording["demonstrations"], recording["physics_steps"])


@pytest.mark.parametrize("task", ["tictactoe", "toolbox"])
def test_the_compared_demonstrations_are_the_librarys_first(task):
    spec = get_task(task)
    compared = spec.compared_demonstrations()
    recording = PrimitiveLibrary.load(spec.library_path).recording
    n = spec.n_demos
    assert compared.sequences == tuple(spec.demonstration_sequences(n))
    assert compared.episodes == n and compared.from_library
    assert compared.physics_steps == sum(recording["physics_steps_per_demonstration"][:n])


def test_demonstrations_not_in_the_recording_have_an_unknown_cost(tmp_path):
    spec = get_task("toolbox")
    (tmp_path / "data").mkdir()
    library = PrimitiveLibrary.load(spec.library_path)
    recording = dict(library.recording, sequences=[["home"]] * library.recording["demonstrations"])
    replace(library, recording=recording).save(tmp_path / "data" / "library.npz")
    compared = replace(spec, folder=tmp_path).compared_demonstrations()
    assert compared.physics_steps is None


V1_TASKS = ("tictactoe-v1", "toolbox-v1")


@pytest.mark.parametrize("task", V1_TASKS)
def test_the_v1_tasks_compare_on_their_shipped_pool(task):
    # Recorded in random situations (``data/compare_v1.demos``), not the library's recording.
    spec = get_task(task)
    compared = spec.compared_demonstrations()
    assert compared.episodes == len(compared.sequences) == 16 and not compared.from_library
    assert compared.physics_steps is not None and compared.physics_steps > 16 * 1000
    language = set(spec.language)
    assert all(sequence in language for sequence in compared.sequences)
    assert len(set(compared.sequences)) > 1  # random situations: not one sequence repeated


def test_recorded_demos_read_back_with_their_physics(tmp_path):
    path = tmp_path / "pool.demos"
    path.write_text(format_recorded_demos([("a", "b"), ("c",)], [30, 12], "two demos"))
    pool = read_recorded_demos(path)
    assert (pool.sequences, pool.episodes, pool.physics_steps) == ((("a", "b"), ("c",)), 2, 42)
    path.write_text("# no costs\na b  # physics_steps 30\nc\n")
    assert read_recorded_demos(path).physics_steps is None  # one line's cost unknown
    with pytest.raises(EnvError, match="2 sequences but 1"):
        format_recorded_demos([("a",), ("b",)], [1], "")
