"""``mpgrammar demos tictactoe-v1``: demonstrations in random situations, with contexts, and a
contextual library; the shipped v1 library covers every primitive."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from envs.recording import load_trajectories
from envs.registry import get_task
from envs.tictactoe.logic import PRIMITIVES_V1, valid_turns_v1
from grammar.demos import read_demos
from primitives.library import PrimitiveLibrary


def test_shipped_v1_library_covers_every_primitive_with_contextual_picks() -> None:
    library = PrimitiveLibrary.load(get_task("tictactoe-v1").library_path)
    assert set(library.names) == set(PRIMITIVES_V1)
    for name in PRIMITIVES_V1:
        context = library[name].context
        if name.startswith("pick_"):
            source = name.removeprefix("pick_")
            assert context is not None and context.names == (
                f"stone_{source}.x",
                f"stone_{source}.y",
            )
        else:
            assert context is None


@pytest.mark.slow
def test_demos_command_records_valid_turns_with_contexts(tmp_path: Path) -> None:
    from experiments.cli import main

    assert main(["demos", "tictactoe-v1", "--n", "6", "--seed", "3", "--out", str(tmp_path)]) == 0
    sequences = [tuple(s) for s in read_demos(tmp_path / "tictactoe-v1.demos")]
    assert len(sequences) == 6 and set(sequences) <= set(valid_turns_v1())
    task, demos = load_trajectories(tmp_path / "tictactoe-v1_trajectories.npz")
    assert task == "tictactoe-v1"
    for demo in demos:
        assert demo.contexts is not None
        for name, context in zip(demo.labels, demo.contexts, strict=True):
            assert (context is not None) == name.startswith("pick_")
            if context is not None:
                assert context.shape == (2,) and np.all(np.isfinite(context))
    library = PrimitiveLibrary.load(tmp_path / "tictactoe-v1_library.npz")
    picks = [name for name in library.names if name.startswith("pick_")]
    assert picks and all(library[name].context is not None for name in picks)
