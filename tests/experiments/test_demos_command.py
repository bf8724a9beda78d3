"""``mpgrammar demos`` writes the DEMOS, follow, trajectory and library files; ``mpgrammar library``
prints a library; user errors exit 2."""

import json

import numpy as np

from experiments.cli import main
from primitives.library import PrimitiveLibrary, Segment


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
    # The follow file is what `induce --follow` reads; `mpgrammar library` prints the same.
    from primitives.library import read_follow_relation

    follow = tmp_path / "tictactoe.follow"
    assert read_follow_relation(follow) == library.follow_relation()
    assert ("home", "place_right") not in library.follow_relation()
    assert main(["library", str(tmp_path / "tictactoe_library.npz")]) == 0
    assert capsys.readouterr().out == follow.read_text()


def test_bad_count_is_one_line_on_stderr_and_status_2(tmp_path, capsys):
    assert main(["demos", "toolbox", "--n", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "mpgrammar demos: error: argument --n: must be a positive integer, got 0 "
        "(see mpgrammar demos --help)"
    ]


def test_bad_library_files_are_one_line_naming_the_file_and_status_2(tmp_path, capsys):
    from primitives.promp import ProMP

    good = tmp_path / "good.npz"
    segment = Segment(np.zeros((5, 7)), np.full(5, 0.08), 0.1)
    PrimitiveLibrary.fit({"home": [segment]}, n_basis=3).save(good)
    assert PrimitiveLibrary.load(good).names == ("home",)
    single = tmp_path / "single.npz"
    ProMP.fit([np.zeros((5, 7))], [1.0], n_basis=3).save(single)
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
        single: "not a mpgrammar.primitive_library file (format 'mpgrammar.promp')",
    }
    capsys.readouterr()
    for path, message in expected.items():
        assert main(["library", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"{path}: " in err[0] and message in err[0], err


def test_negative_seed_and_unwritable_out_fail_before_recording(tmp_path, capsys):
    assert main(["demos", "tictactoe", "--n", "1", "--seed", "-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "mpgrammar demos: error: argument --seed: must be an integer from 0 to 4294967295, "
        "got -1 (see mpgrammar demos --help)"
    ]
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["demos", "toolbox", "--n", "1", "--out", str(blocker)]) == 2
    captured = capsys.readouterr()
    assert "[1/1]" not in captured.err  # nothing was recorded (a toolbox demo takes seconds)
    assert captured.err.strip().splitlines()[-1].endswith(f"'{blocker}'")
