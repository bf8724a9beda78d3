"""PrimitiveLibrary: fitting from segments, can_follow, the follow relation, the library file."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from primitives.errors import PrimitiveError
from primitives.hand import GRIPPER_CLOSED_M, GRIPPER_OPEN_M
from primitives.library import PrimitiveLibrary, Segment
from primitives.promp import ProMP

HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
SUPPLY = HOME + np.array([0.5, 0.3, 0.0, 0.4, 0.0, -0.2, 0.0])
BOARD = HOME + np.array([-0.4, 0.35, 0.1, 0.45, 0.0, -0.25, 0.2])
# One task cycle: home -> supply (pick), grasp, supply -> board (place), release, board -> home.
CYCLE = ("pick", "close", "place", "open", "home")


def _motion(start: np.ndarray, end: np.ndarray, n_steps: int) -> np.ndarray:
    s = np.linspace(0, 1, n_steps)[:, None]
    return start + (end - start) * (10 * s**3 - 15 * s**4 + 6 * s**5)  # minimum-jerk profile


def synthetic_segments(rng: np.random.Generator, n_demos: int) -> dict[str, list[Segment]]:
    """Segments of ``n_demos`` task cycles at 100 Hz; consecutive segments share their boundary."""
    segments: dict[str, list[Segment]] = {name: [] for name in CYCLE}
    for _ in range(n_demos):
        supply = SUPPLY + 0.01 * rng.standard_normal(7)
        board = BOARD + 0.01 * rng.standard_normal(7)
        closed = GRIPPER_CLOSED_M + 0.002 * rng.random()
        state = np.append(HOME + 0.002 * rng.standard_normal(7), GRIPPER_OPEN_M)
        targets = {
            "pick": np.append(supply, GRIPPER_OPEN_M),
            "close": np.append(supply, closed),
            "place": np.append(board, closed),
            "open": np.append(board, GRIPPER_OPEN_M),
            "home": np.append(HOME + 0.002 * rng.standard_normal(7), GRIPPER_OPEN_M),
        }
        for name in CYCLE:
            n_steps = int(
                rng.integers(40, 60) if name in ("close", "open") else rng.integers(120, 200)
            )
            path = _motion(state, targets[name], n_steps)
            segments[name].append(Segment(path[:, :7], path[:, 7], (n_steps - 1) / 100.0))
            state = path[-1]
    return segments


@pytest.fixture(scope="module")
def library() -> PrimitiveLibrary:
    return PrimitiveLibrary.fit(synthetic_segments(np.random.default_rng(0), 12), n_basis=12)


def test_kinds_and_dofs(library: PrimitiveLibrary) -> None:
    assert library.names == CYCLE
    assert library["close"].kind == "hand" and library["close"].promp.n_dofs == 1
    assert library["pick"].kind == "arm" and library["pick"].promp.n_dofs == 7
    assert library["open"].dofs == slice(7, 8)
    np.testing.assert_allclose(library["home"].end.mean[:7], HOME, atol=0.01)


def test_can_follow_holds_for_consecutive_segments(library: PrimitiveLibrary) -> None:
    for first, second in zip(CYCLE, CYCLE[1:] + CYCLE[:1], strict=True):
        assert library.can_follow(first, second), (first, second)


@pytest.mark.parametrize(
    ("first", "second"),
    [("home", "place"), ("pick", "place"), ("home", "open"), ("open", "pick"), ("close", "close")],
)
def test_can_follow_fails_for_far_apart_states(
    library: PrimitiveLibrary, first: str, second: str
) -> None:
    assert not library.can_follow(first, second)
    assert library.follow_distance(first, second) > library.follow_threshold


def test_follow_relation_is_exactly_the_demonstrated_pairs(library: PrimitiveLibrary) -> None:
    expected = set(zip(CYCLE, CYCLE[1:] + CYCLE[:1], strict=True))
    assert library.follow_relation() == frozenset(expected)
    assert library.follow_threshold == pytest.approx(26.1245, abs=1e-3)


def test_gaussian_measure_needs_the_floor_for_a_single_demonstration() -> None:
    # One demo: all state covariances are ~0, so without the floor any offset is "far".
    segments = synthetic_segments(np.random.default_rng(1), 1)
    lib = PrimitiveLibrary.fit(segments, follow_measure="gaussian")
    assert lib.can_follow("pick", "close") and lib.can_follow("home", "pick")
    tight = PrimitiveLibrary.fit(segments, follow_measure="gaussian", state_std_floor=np.zeros(8))
    assert tight.can_follow("pick", "close")  # shared boundary: exactly zero offset
    assert not tight.can_follow("home", "pick")  # 2 mrad home jitter over a zero covariance
    with pytest.raises(PrimitiveError, match="> 0"):
        PrimitiveLibrary.fit(segments, state_std_floor=np.zeros(8))


def _still(state: np.ndarray, n_steps: int = 20) -> Segment:
    return Segment(np.tile(state[:7], (n_steps, 1)), np.full(n_steps, state[7]), 0.2)


def _move(start: np.ndarray, end: np.ndarray, n_steps: int = 50) -> Segment:
    path = _motion(start, end, n_steps)
    return Segment(path[:, :7], path[:, 7], 0.5)


def test_nearest_measure_keeps_modes_apart_and_rare_transitions() -> None:
    # "back" starts after "left" (19 demos), "right" (20) or "rare" (1 demo, away from both);
    # "mid" ends between left and right. A pooled Gaussian of back's start covers mid; the
    # mixture of demonstrated states does not.
    rng = np.random.default_rng(3)
    left, right = np.append(BOARD - 0.3, 0.08), np.append(BOARD + 0.3, 0.08)
    rare = np.append(BOARD + 0.4 * np.array([1, -1, 1, -1, 1, -1, 1]), 0.08)
    mid, home = np.append(BOARD, 0.08), np.append(HOME, 0.08)
    segments: dict[str, list[Segment]] = {
        "left": [],
        "right": [],
        "rare": [],
        "mid": [],
        "back": [],
    }
    for name, target, count in (("left", left, 19), ("right", right, 20), ("rare", rare, 1)):
        for _ in range(count):
            end = target + np.append(0.005 * rng.standard_normal(7), 0.0)
            segments[name].append(_move(home, end))
            segments["back"].append(_move(end, home))
    segments["mid"] = [_move(home, mid + np.append(0.005 * rng.standard_normal(7), 0.0))]
    nearest = PrimitiveLibrary.fit(segments)
    gaussian = PrimitiveLibrary.fit(segments, follow_measure="gaussian")
    for first in ("left", "right", "rare"):
        assert nearest.can_follow(first, "back"), first
    assert not nearest.can_follow("mid", "back")
    assert gaussian.can_follow("mid", "back")  # the blur the nearest measure avoids
    assert not gaussian.can_follow("rare", "back")  # 1 in 40: outside the pooled Gaussian
    assert nearest.follow_distance("left", "back") == 0.0  # shared boundary states


def test_nearest_distance_is_half_the_floor_scaled_squared_gap() -> None:
    # Two single-state primitives 0.1 rad apart on joint 3: (0.1 / 0.02)^2 / 2 = 12.5.
    a, b = np.append(HOME, 0.08), np.append(HOME, 0.08)
    b[3] += 0.1
    lib = PrimitiveLibrary.fit({"a": [_still(a)], "b": [_still(b)]})
    assert lib.follow_distance("a", "b") == pytest.approx(12.5)
    assert lib.can_follow("a", "b") and lib.can_follow("a", "a")
    b[3] += 0.1  # 0.2 rad: 50 > 26.12
    far = PrimitiveLibrary.fit({"a": [_still(a)], "b": [_still(b)]})
    assert not far.can_follow("a", "b")


def test_save_load_round_trips_exactly(library: PrimitiveLibrary, tmp_path: Path) -> None:
    path = tmp_path / "tictactoe.library"
    library.save(path)
    loaded = PrimitiveLibrary.load(path)
    assert loaded.names == library.names
    assert loaded.follow_prob == library.follow_prob
    assert loaded.follow_measure == library.follow_measure
    np.testing.assert_array_equal(loaded.state_std_floor, library.state_std_floor)
    for original, restored in zip(library, loaded, strict=True):
        assert (restored.name, restored.kind) == (original.name, original.kind)
        for side in ("start", "end"):
            for key in ("mean", "cov", "samples"):
                restored_array = getattr(getattr(restored, side), key)
                np.testing.assert_array_equal(restored_array, getattr(getattr(original, side), key))
        for key in ("weight_mean", "weight_cov"):
            np.testing.assert_array_equal(
                getattr(restored.promp, key), getattr(original.promp, key)
            )
        assert restored.promp.basis_width == original.promp.basis_width
        assert restored.promp.duration_s == original.promp.duration_s
    assert loaded.follow_relation() == library.follow_relation()


def _rewrite_header(path: Path, **changes: object) -> None:
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    header = json.loads(str(arrays["header"]))
    header.update(changes)
    arrays["header"] = np.array(json.dumps(header))
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)


def _save_without(library: PrimitiveLibrary, path: Path, entry: str) -> None:
    """Save ``library`` to ``path``, then rewrite the file without the array ``entry``."""
    library.save(path)
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files if key != entry}
    assert len(arrays) == len(data.files) - 1
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)


def test_missing_library_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(PrimitiveError, match=r"absent\.npz: no such"):
        PrimitiveLibrary.load(tmp_path / "absent.npz")


@pytest.mark.parametrize("keep_fraction", [0.0, 0.1, 0.5, 0.9, 0.99])
def test_truncated_library_file_is_named(
    library: PrimitiveLibrary, tmp_path: Path, keep_fraction: float
) -> None:
    path = tmp_path / "cut.npz"
    library.save(path)
    content = path.read_bytes()
    path.write_bytes(content[: int(len(content) * keep_fraction)])
    with pytest.raises(PrimitiveError, match=r"cut\.npz"):
        PrimitiveLibrary.load(path)


@pytest.mark.parametrize("version", [0, 4, "2", None])
def test_wrong_version_library_file_is_named(
    library: PrimitiveLibrary, tmp_path: Path, version: object
) -> None:
    path = tmp_path / "other_version.npz"
    library.save(path)
    _rewrite_header(path, version=version)
    with pytest.raises(
        PrimitiveError, match=rf"other_version\.npz.*version {version!r} is not supported"
    ):
        PrimitiveLibrary.load(path)


def test_other_files_are_not_libraries(tmp_path: Path) -> None:
    promp_path = tmp_path / "single.npz"
    ProMP.fit([np.zeros((5, 7))], [1.0], n_basis=3).save(promp_path)
    with pytest.raises(PrimitiveError, match=r"single\.npz: not a mpgrammar.primitive_library"):
        PrimitiveLibrary.load(promp_path)
    text = tmp_path / "notes.txt"
    text.write_text("pick_near close place_left open home\n")
    with pytest.raises(PrimitiveError, match=r"notes\.txt"):
        PrimitiveLibrary.load(text)
    plain = tmp_path / "plain.npz"
    np.savez(plain, x=np.zeros(3))
    with pytest.raises(PrimitiveError, match=r"plain\.npz: not a .*no 'header'"):
        PrimitiveLibrary.load(plain)


def test_library_with_missing_entry_is_named(library: PrimitiveLibrary, tmp_path: Path) -> None:
    path = tmp_path / "partial.npz"
    _save_without(library, path, "2/end_cov")
    with pytest.raises(PrimitiveError, match=r"partial\.npz.*end_cov"):
        PrimitiveLibrary.load(path)


def test_bad_segments_and_names_are_reported(library: PrimitiveLibrary) -> None:
    with pytest.raises(PrimitiveError, match=r"unknown primitive 'pik_near'"):
        library["pik_near"]
    with pytest.raises(PrimitiveError, match=r"\(n_steps >= 2, 7\)"):
        Segment(np.zeros((10, 6)), np.zeros(10), 1.0)
    with pytest.raises(PrimitiveError, match="gripper"):
        Segment(np.zeros((10, 7)), np.zeros(9), 1.0)
    with pytest.raises(PrimitiveError, match="duration_s"):
        Segment(np.zeros((10, 7)), np.zeros((10, 1)), 0.0)
    with pytest.raises(PrimitiveError, match=r"primitive 'home': no segments"):
        PrimitiveLibrary.fit({"home": []})


def test_values_are_immutable(library: PrimitiveLibrary) -> None:
    primitive = library["pick"]
    for array in (primitive.start.mean, primitive.end.cov, primitive.promp.weight_mean):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    source = np.zeros((5, 7))
    segment = Segment(source, np.zeros(5), 1.0)
    source[0, 0] = 3.0  # the segment holds its own copy
    assert segment.qpos[0, 0] == 0.0


def test_version_1_file_is_read_with_the_gaussian_measure(
    library: PrimitiveLibrary, tmp_path: Path
) -> None:
    # Version 1 stored only the Gaussians: no "*_samples" arrays, no "follow_measure".
    path = tmp_path / "v1.npz"
    library.save(path)
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files if not key.endswith("_samples")}
    header = json.loads(str(arrays["header"]))
    header["version"] = 1
    del header["follow_measure"]
    arrays["header"] = np.array(json.dumps(header))
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)
    old = PrimitiveLibrary.load(path)
    assert old.follow_measure == "gaussian"
    assert old["home"].start.samples is None
    gaussian = PrimitiveLibrary(library.primitives, follow_measure="gaussian")
    assert old.follow_relation() == gaussian.follow_relation()


def test_version_2_file_without_samples_is_named(library: PrimitiveLibrary, tmp_path: Path) -> None:
    path = tmp_path / "nosamples.npz"
    _save_without(library, path, "1/start_samples")
    with pytest.raises(PrimitiveError, match=r"nosamples\.npz: primitive 'close'.*demonstrated"):
        PrimitiveLibrary.load(path)


def test_saved_file_honours_the_umask(library: PrimitiveLibrary, tmp_path: Path) -> None:
    previous = os.umask(0o022)
    try:
        library.save(tmp_path / "shipped.npz")
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "shipped.npz").stat().st_mode) == 0o644
