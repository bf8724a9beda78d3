"""``mpgrammar demos``: writes the DEMOS file, trajectories and library; user errors exit 2."""

import json

import numpy as np

from experiments.cli import main
from primitives.library import PrimitiveLibrary


def test_demos_command_writes_its_files(tmp_path, capsys):
    assert main(["demos", "tictactoe", "--n", "2", "--seed", "3", "--out", str(tmp_path)]) == 0
    lines = (tmp_path / "tictactoe.demos").read_text().splitlines()
    assert lines[1:] == [
        "pick_far close place_right open home",
        "pick_near close place_right open home",
    ]
    assert (tmp_path / "tictactoe_trajectories.npz").is_file()
    library = PrimitiveLibrary.load(tmp_path / "tictactoe_library.npz")
    assert set(library.names) == {"pick_far", "pick_near", "close", "place_right", "open", "home"}
    captured = capsys.readouterr()
    assert "[2/2]" in captured.err and "tictactoe_library.npz" in captured.out


def test_bad_count_is_one_line_on_stderr_and_status_2(tmp_path, capsys):
    assert main(["demos", "toolbox", "--n", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mpgrammar demos: error: --n must be at least 1, got 0"]


def test_demos_follow_file_is_what_induce_reads_and_library_command_prints_it(tmp_path, capsys):
    from experiments.commands.induce_commands import _read_follow

    assert main(["demos", "tictactoe", "--n", "4", "--seed", "3", "--out", str(tmp_path)]) == 0
    library = PrimitiveLibrary.load(tmp_path / "tictactoe_library.npz")
    follow = tmp_path / "tictactoe.follow"
    assert _read_follow(str(follow)) == library.follow_relation()
    assert ("home", "place_left") not in library.follow_relation()
    capsys.readouterr()
    assert main(["library", str(tmp_path / "tictactoe_library.npz")]) == 0
    assert capsys.readouterr().out == follow.read_text()


def test_bad_library_files_are_one_line_naming_the_file_and_status_2(tmp_path, capsys):
    good = tmp_path / "good.npz"
    assert main(["demos", "tictactoe", "--n", "1", "--seed", "3", "--out", str(tmp_path)]) == 0
    (tmp_path / "tictactoe_library.npz").rename(good)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[:5000])
    text = tmp_path / "text.npz"
    text.write_text("pick_near close\n")
    with np.load(good) as data:
        arrays = dict(data)
    header = json.loads(str(arrays["header"]))
    header["version"] = 99
    arrays["header"] = np.array(json.dumps(header))
    future = tmp_path / "future.npz"
    np.savez(future, **arrays)
    expected = {
        tmp_path / "missing.npz": "no such",
        truncated: "truncated",
        text: "truncated, or not an npz archive",  # numpy would complain about pickled data
        future: "version 99 is not supported",
        tmp_path: "not a regular file",
    }
    capsys.readouterr()
    for path, message in expected.items():
        assert main(["library", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"{path}: " in err[0] and message in err[0], err


def test_negative_seed_and_unwritable_out_fail_before_recording(tmp_path, capsys):
    assert main(["demos", "tictactoe", "--n", "1", "--seed", "-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mpgrammar demos: error: --seed must be a non-negative integer, got -1"]
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["demos", "toolbox", "--n", "1", "--out", str(blocker)]) == 2
    captured = capsys.readouterr()
    assert "[1/1]" not in captured.err  # nothing was recorded (a toolbox demo takes seconds)
    assert captured.err.strip().splitlines()[-1].endswith(f"'{blocker}'")
