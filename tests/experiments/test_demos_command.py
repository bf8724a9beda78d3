"""``mpgrammar demos``: writes the DEMOS file, trajectories and library; user errors exit 2."""

from experiments.cli import main
from primitives.library import PrimitiveLibrary


def test_demos_command_writes_the_three_files(tmp_path, capsys):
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
