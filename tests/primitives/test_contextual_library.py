"""A library with contextual primitives: fitting, execution in a context, can_follow, the file."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from primitives.errors import PrimitiveError
from primitives.hand import GRIPPER_CLOSED_M, GRIPPER_OPEN_M
from primitives.library import PrimitiveLibrary, Segment

HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
SUPPLY = HOME + np.array([0.5, 0.3, 0.0, 0.4, 0.0, -0.2, 0.0])
BOARD = HOME + np.array([-0.4, 0.35, 0.1, 0.45, 0.0, -0.25, 0.2])
#: Joint offset of the grasp pose per metre of object offset (x, y): the true context map.
JACOBIAN = np.array(
    [[1.5, -0.8], [0.6, 1.1], [0.0, 0.4], [-1.2, 0.3], [0.2, 0.0], [0.9, -0.5], [0.0, 0.7]]
)
CYCLE = ("pick", "close", "place", "open", "home")
NAMES = ("stone.x", "stone.y")
NOISE_RAD = 0.003


def _motion(start: np.ndarray, end: np.ndarray, n_steps: int) -> np.ndarray:
    s = np.linspace(0, 1, n_steps)[:, None]
    return start + (end - start) * (10 * s**3 - 15 * s**4 + 6 * s**5)


def contextual_segments(rng: np.random.Generator, n_demos: int) -> dict[str, list[Segment]]:
    """Task cycles whose grasp pose is SUPPLY + JACOBIAN @ c for an object offset c (m)."""
    segments: dict[str, list[Segment]] = {name: [] for name in CYCLE}
    for _ in range(n_demos):
        offset = rng.uniform(-0.06, 0.06, 2)
        supply = SUPPLY + JACOBIAN @ offset + NOISE_RAD * rng.standard_normal(7)
        board = BOARD + NOISE_RAD * rng.standard_normal(7)
        state = np.append(HOME + 0.002 * rng.standard_normal(7), GRIPPER_OPEN_M)
        targets = {
            "pick": np.append(supply, GRIPPER_OPEN_M),
            "close": np.append(supply, GRIPPER_CLOSED_M),
            "place": np.append(board, GRIPPER_CLOSED_M),
            "open": np.append(board, GRIPPER_OPEN_M),
            "home": np.append(HOME + 0.002 * rng.standard_normal(7), GRIPPER_OPEN_M),
        }
        for name in CYCLE:
            n_steps = int(
                rng.integers(40, 60) if name in ("close", "open") else rng.integers(100, 160)
            )
            path = _motion(state, targets[name], n_steps)
            context = offset if name == "pick" else None
            segments[name].append(Segment(path[:, :7], path[:, 7], (n_steps - 1) / 100.0, context))
            state = path[-1]
    return segments


def _without_contexts(segments: dict[str, list[Segment]]) -> dict[str, list[Segment]]:
    return {
        name: [dataclasses.replace(s, context=None) for s in demos]
        for name, demos in segments.items()
    }


def _save_rewritten(
    library: PrimitiveLibrary, path: Path, version: int | None = None, drop: str = ""
) -> None:
    """Save ``library``, then rewrite the file with another header version or an array less."""
    library.save(path)
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files if key != drop}
    if version is not None:
        header = json.loads(str(arrays["header"]))
        header["version"] = version
        arrays["header"] = np.array(json.dumps(header))
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)


@pytest.fixture(scope="module")
def segments() -> dict[str, list[Segment]]:
    return contextual_segments(np.random.default_rng(40), 60)


@pytest.fixture(scope="module")
def library(segments: dict[str, list[Segment]]) -> PrimitiveLibrary:
    return PrimitiveLibrary.fit(segments, n_basis=12, cov_reg=1e-6, context_names={"pick": NAMES})


def test_only_primitives_with_contexts_become_contextual(library: PrimitiveLibrary) -> None:
    assert library["pick"].context is not None
    assert library["pick"].context.names == NAMES
    assert [p.name for p in library if p.context is None] == ["close", "place", "open", "home"]


def test_marginals_and_can_follow_are_those_of_the_non_contextual_fit(
    library: PrimitiveLibrary, segments: dict[str, list[Segment]]
) -> None:
    plain = PrimitiveLibrary.fit(_without_contexts(segments), n_basis=12, cov_reg=1e-6)
    for ours, theirs in zip(library, plain, strict=True):
        np.testing.assert_array_equal(ours.promp.weight_mean, theirs.promp.weight_mean)
        np.testing.assert_array_equal(ours.promp.weight_cov, theirs.promp.weight_cov)
        for side in ("start", "end"):
            np.testing.assert_array_equal(
                getattr(ours, side).samples, getattr(theirs, side).samples
            )
            np.testing.assert_array_equal(getattr(ours, side).cov, getattr(theirs, side).cov)
    assert library.follow_relation() == plain.follow_relation()
    assert ("pick", "close") in library.follow_relation()


def test_execution_in_a_context_reaches_the_true_grasp_pose(library: PrimitiveLibrary) -> None:
    # Seed 40, 60 demos, grasp noise 3 mrad per joint: the regression's prediction at an unseen
    # offset has an error of about 3 mrad * sqrt(3 / 60) plus the fit's; tolerance 4 mrad. The
    # marginal (no context) misses by the map times the offset: more than 0.05 rad.
    pick = library["pick"]
    for offset in (np.array([0.05, -0.04]), np.array([-0.03, 0.055])):
        truth = SUPPLY + JACOBIAN @ offset
        end = pick.end_given(offset)
        np.testing.assert_allclose(end.mean[:7], truth, atol=4e-3)
        assert end.samples is None and np.all(np.linalg.eigvalsh(end.cov) > 0)
        path = pick.promp_given(offset).condition_on_start(HOME).trajectory(50)
        np.testing.assert_allclose(path[0], HOME, atol=1e-8)
        np.testing.assert_allclose(path[-1], truth, atol=4e-3)
        assert np.abs(pick.promp.trajectory(50)[-1] - truth).max() > 0.05
    # The conditional end spread is the grasp noise, not the spread over the offsets.
    assert (
        np.sqrt(pick.end_given(np.zeros(2)).cov[0, 0]) < 2 * NOISE_RAD < np.sqrt(pick.end.cov[0, 0])
    )


def test_end_given_matches_the_explicit_joint_gaussian_of_end_state_and_context(
    library: PrimitiveLibrary, segments: dict[str, list[Segment]]
) -> None:
    ends = np.stack([s.end_state for s in segments["pick"]])
    contexts = np.stack([s.context for s in segments["pick"]])
    joint = np.cov(np.hstack([ends, contexts]), rowvar=False)
    joint[:8, :8] += 1e-8 * np.eye(8)  # state_cov_reg
    joint[8:, 8:] += 1e-8 * np.eye(2)  # context_reg
    observed = np.array([0.02, 0.01])
    gain = joint[:8, 8:] @ np.linalg.inv(joint[8:, 8:])
    expected_mean = ends.mean(axis=0) + gain @ (observed - contexts.mean(axis=0))
    expected_cov = joint[:8, :8] - gain @ joint[8:, :8]
    end = library["pick"].end_given(observed)
    np.testing.assert_allclose(end.mean, expected_mean, atol=1e-10)
    np.testing.assert_allclose(end.cov, expected_cov, atol=1e-10)


def test_without_a_context_a_primitive_runs_its_marginal(library: PrimitiveLibrary) -> None:
    pick, home = library["pick"], library["home"]
    assert pick.promp_given(None) is pick.promp and pick.end_given(None) is pick.end
    assert home.promp_given(None) is home.promp
    with pytest.raises(PrimitiveError, match="'home' takes no context"):
        home.promp_given([0.0, 0.0])
    with pytest.raises(PrimitiveError, match="'home' takes no context"):
        home.end_given([0.0, 0.0])
    with pytest.raises(PrimitiveError, match=r"'pick'.*2 finite numbers \(stone.x, stone.y\)"):
        pick.promp_given([0.0, 0.0, 0.0])


def test_inconsistent_contexts_are_named(segments: dict[str, list[Segment]]) -> None:
    picks = segments["pick"][:4]
    mixed = {"pick": [*picks[:2], dataclasses.replace(picks[2], context=None)]}
    with pytest.raises(PrimitiveError, match=r"'pick': 2 of 3 segments carry a context"):
        PrimitiveLibrary.fit(mixed)
    sizes = {"pick": [picks[0], dataclasses.replace(picks[1], context=np.zeros(3))]}
    with pytest.raises(PrimitiveError, match=r"'pick': segment contexts have different sizes"):
        PrimitiveLibrary.fit(sizes)
    with pytest.raises(PrimitiveError, match=r"'pick': 3 context names for contexts of 2"):
        PrimitiveLibrary.fit({"pick": picks}, context_names={"pick": ("a", "b", "c")})
    with pytest.raises(PrimitiveError, match=r"'close': context names given, but no segment"):
        PrimitiveLibrary.fit({"close": segments["close"][:2]}, context_names={"close": ("a",)})
    with pytest.raises(PrimitiveError, match="context must be a non-empty finite vector"):
        dataclasses.replace(picks[0], context=np.array([np.inf, 0.0]))
    default = PrimitiveLibrary.fit({"pick": picks})
    assert default["pick"].context is not None
    assert default["pick"].context.names == ("context_0", "context_1")


def test_contextual_library_round_trips_as_version_3(
    library: PrimitiveLibrary, tmp_path: Path
) -> None:
    path = tmp_path / "contextual.npz"
    library.save(path)
    with np.load(path) as data:
        assert json.loads(str(data["header"]))["version"] == 3
    loaded = PrimitiveLibrary.load(path)
    original, restored = library["pick"].context, loaded["pick"].context
    assert original is not None and restored is not None
    assert restored.names == original.names
    for key in ("samples", "mean", "cov", "weight_cross_cov", "end_cross_cov"):
        np.testing.assert_array_equal(getattr(restored, key), getattr(original, key))
    assert [p.context is None for p in loaded] == [p.context is None for p in library]
    offset = np.array([0.01, -0.02])
    np.testing.assert_array_equal(
        loaded["pick"].promp_given(offset).weight_mean,
        library["pick"].promp_given(offset).weight_mean,
    )


def test_non_contextual_library_is_still_written_as_version_2(
    segments: dict[str, list[Segment]], tmp_path: Path
) -> None:
    plain = PrimitiveLibrary.fit(_without_contexts(segments), n_basis=12)
    path = tmp_path / "plain.npz"
    plain.save(path)
    with np.load(path) as data:
        header = json.loads(str(data["header"]))
        assert header["version"] == 2
        assert not any("context" in key for key in data.files)
        assert all("context" not in entry for entry in header["primitives"])


def test_a_context_in_a_version_2_file_is_rejected(
    library: PrimitiveLibrary, tmp_path: Path
) -> None:
    path = tmp_path / "mislabelled.npz"
    _save_rewritten(library, path, version=2)
    with pytest.raises(PrimitiveError, match=r"mislabelled\.npz: primitive 'pick': a context"):
        PrimitiveLibrary.load(path)


def test_a_contextual_file_with_a_missing_context_array_is_named(
    library: PrimitiveLibrary, tmp_path: Path
) -> None:
    path = tmp_path / "partial.npz"
    _save_rewritten(library, path, drop="0/context_end_cross_cov")
    with pytest.raises(PrimitiveError, match=r"partial\.npz.*context_end_cross_cov"):
        PrimitiveLibrary.load(path)
