"""Recorded demonstrations: segmentation, files, the learned library and its can_follow relation."""

import json
from pathlib import Path

import numpy as np
import pytest

from envs.errors import EnvError
from envs.recording import (
    load_trajectories,
    record_and_learn,
    save_trajectories,
)
from envs.registry import get_task
from primitives.library import PrimitiveLibrary

ARM = ("pick_far", "pick_near", "place_left", "place_right", "home")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    return out, record_and_learn("tictactoe", 4, seed=11, out_dir=out)


def test_demos_file_lists_the_four_turns_one_per_line(recorded):
    out, output = recorded
    lines = [
        line.split()
        for line in output.demos_path.read_text().splitlines()
        if line and not line.startswith("#")
    ]
    assert [tuple(line) for line in lines] == list(get_task("tictactoe").demonstrations)


def test_segments_are_contiguous_and_start_where_the_previous_one_ended(recorded):
    _, output = recorded
    task, demos = load_trajectories(output.trajectories_path)
    assert task == "tictactoe" and len(demos) == 4
    for demo in demos:
        segments = demo.segments()
        assert [label for label, _ in segments] == list(demo.labels)
        for (_, before), (_, after) in zip(segments, segments[1:], strict=False):
            np.testing.assert_array_equal(before.end_state, after.start_state)
        # The gripper closes only in `close` and opens only in `open`.
        gripper = {label: seg.gripper for label, seg in segments}
        assert gripper["close"][-1] == pytest.approx(0.0) and gripper["open"][-1] == 0.08


def test_can_follow_holds_for_every_recorded_pair_and_fails_for_distant_states(recorded):
    _, output = recorded
    library = output.library
    _, demos = load_trajectories(output.trajectories_path)
    for demo in demos:
        for first, second in zip(demo.labels, demo.labels[1:], strict=False):
            assert library.can_follow(first, second), (first, second)
    for place in ("place_left", "place_right"):
        assert not library.can_follow("home", place)
    assert not library.can_follow("home", "open")  # open needs the hand at a cell, closed
    assert not library.can_follow("pick_near", "place_left")  # place needs a closed hand


@pytest.mark.parametrize("task", ["tictactoe", "toolbox"])
def test_shipped_library_relation_contains_every_demonstrated_pair(task):
    library = PrimitiveLibrary.load(get_task(task).library_path)
    pairs = {
        pair for seq in get_task(task).demonstrations for pair in zip(seq, seq[1:], strict=False)
    }
    assert set(library.names) == {name for seq in get_task(task).demonstrations for name in seq}
    assert pairs <= library.follow_relation()
    carry = ("place_left", "place_right") if task == "tictactoe" else ("give_board", "give_screw")
    assert all(not library.can_follow("home", name) for name in carry)


def test_trajectory_file_errors_name_the_file(tmp_path, recorded):
    _, output = recorded
    missing = tmp_path / "missing.npz"
    with pytest.raises(EnvError, match="missing.npz"):
        load_trajectories(missing)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(output.trajectories_path.read_bytes()[:200])
    with pytest.raises(EnvError, match="truncated.npz"):
        load_trajectories(truncated)
    _, demos = load_trajectories(output.trajectories_path)
    save_trajectories(tmp_path / "ok.npz", "tictactoe", demos)
    with np.load(tmp_path / "ok.npz") as data:
        arrays = dict(data)
    header = json.loads(str(arrays["header"]))
    header["version"] = 99
    arrays["header"] = np.array(json.dumps(header))
    np.savez(tmp_path / "future.npz", **arrays)
    with pytest.raises(EnvError, match="future.npz: demonstrations file version 99"):
        load_trajectories(tmp_path / "future.npz")


def test_bad_counts_and_tasks_are_user_errors(tmp_path):
    with pytest.raises(EnvError, match="at least 1"):
        record_and_learn("tictactoe", 0, 0, tmp_path)
    with pytest.raises(EnvError, match="unknown task"):
        record_and_learn("chess", 1, 0, tmp_path)


def test_demonstrations_of_the_same_turn_vary_naturally(tmp_path):
    from envs.recording import record_demonstrations

    demos = record_demonstrations("tictactoe", 5, seed=2)
    first, fifth = demos[0].segments(), demos[4].segments()  # both pick_far ... place_right
    assert demos[0].labels == demos[4].labels
    arm = [(a, b) for (label, a), (_, b) in zip(first, fifth, strict=True) if label in ARM]
    # Different jitter, via-point noise and timing: the joint paths differ, but stay close.
    assert any(a.duration_s != b.duration_s for a, b in arm)
    for a, b in arm:
        gap = np.abs(a.end_state[:7] - b.end_state[:7]).max()
        assert 1e-4 < gap < 0.2


@pytest.mark.parametrize("task", ["tictactoe", "toolbox"])
def test_demonstrated_sequences_are_the_papers(task):
    from grammar.demos import read_demos

    paper = Path(__file__).parents[2] / "envs" / task / "data" / f"{task}.demos"
    assert {tuple(demo) for demo in read_demos(paper)} == set(get_task(task).demonstrations)


def test_the_learned_library_records_its_recording(recorded):
    # What compare charges to every agent: the demonstrations and their physics steps.
    from envs.executor import CONTROL_STEPS

    out, output = recorded
    recording = PrimitiveLibrary.load(output.library_path).recording
    _, demos = load_trajectories(output.trajectories_path)
    assert recording["demonstrations"] == 4 and recording["seed"] == 11
    assert recording["sequences"] == [list(d.labels) for d in demos]
    per_demo = recording["physics_steps_per_demonstration"]
    assert sum(per_demo) == recording["physics_steps"]
    for steps, demo in zip(per_demo, demos, strict=True):
        assert steps >= (len(demo.states) - 1) * CONTROL_STEPS
