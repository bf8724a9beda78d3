"""The figure of every twin run (``python -m experiments.studies.twins.curves``): runs read back
from their folders, one panel per task, and a folder that is not a run refused."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments.studies.twins.curves import curve_panels, main, read_twin_curve


def _twin_run(folder: Path, success: list[float], summary: dict | None = None) -> Path:
    """A fake ``twin-train`` run folder: a learning curve with ``success`` every 4096 decisions."""
    from agents.training import CURVE_FIELDS

    folder.mkdir()
    lines = [",".join(CURVE_FIELDS)]
    for index, rate in enumerate(success):
        row = {**dict.fromkeys(CURVE_FIELDS, 0.0), "env_steps": 4096 * index, "success_rate": rate}
        lines.append(",".join(str(row[field]) for field in CURVE_FIELDS))
    (folder / "learning_curve.csv").write_text("\n".join(lines) + "\n")
    if summary is not None:
        (folder / "summary.json").write_text(json.dumps(summary))
    return folder


def test_twin_curves_draws_one_panel_per_task_and_one_line_per_run(tmp_path: Path) -> None:
    first = _twin_run(
        tmp_path / "tictactoe-ppo-setting1-seed0",
        [0.0, 0.5, 0.95],
        {"task": "tictactoe", "kind": "ppo", "seed": 0},
    )
    second = _twin_run(tmp_path / "toolbox-v1-maskable-ppo-setting3-seed2-1env", [0.1, 0.2])
    out = tmp_path / "curves.png"
    assert main(["--out", str(out), str(second), str(first)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    panels = curve_panels([read_twin_curve(second), read_twin_curve(first)])
    assert list(panels) == ["tictactoe twin", "toolbox-v1 twin"]  # v0 tasks first
    assert list(panels["toolbox-v1 twin"]) == ["maskable-ppo setting 3 seed 2 (1env)"]
    rows = panels["tictactoe twin"]["ppo setting 1 seed 0"]
    assert [(r["env_steps"], r["success_rate"]) for r in rows] == [
        (0.0, 0.0),
        (4096.0, 0.5),
        (8192.0, 0.95),
    ]


def test_twin_curves_refuses_a_folder_without_a_curve_or_with_another_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = _twin_run(tmp_path / "kitchen-ppo-setting1-seed0", [0.0, 0.1])
    empty = tmp_path / "kitchen-maskable-ppo-setting1-seed1"
    empty.mkdir()
    out = tmp_path / "curves.png"
    assert main(["--out", str(out), str(good), str(empty)]) == 2
    error = capsys.readouterr().err
    assert f"{empty / 'learning_curve.csv'}: no learning curve" in error
    assert not out.exists()  # named but missing: an error, never a figure without the run
    wrong = _twin_run(
        tmp_path / "toolbox-ppo-setting1-seed1",
        [0.0],
        {"task": "toolbox", "kind": "ppo", "seed": 0},
    )
    assert main(["--out", str(out), str(wrong)]) == 2
    assert "disagree with the folder name 'toolbox-ppo-setting1-seed1'" in capsys.readouterr().err
    assert main(["--out", str(out), str(tmp_path)]) == 2
    assert "not a twin run folder" in capsys.readouterr().err
    assert not out.exists()
