"""ProMP: basis, fitting, moments, sampling, conditioning and file round trips."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from primitives.basis import rbf_basis, rbf_basis_derivative
from primitives.errors import PrimitiveError
from primitives.promp import ProMP


def noisy_sinusoids(
    rng: np.random.Generator, n_demos: int, n_dofs: int, noise: float
) -> tuple[list[np.ndarray], list[float]]:
    """Demonstrations y_d(z) = a sin(2 pi f_d z + p_d) + offset, of 150..400 samples at 200 Hz."""
    trajectories, durations = [], []
    for _ in range(n_demos):
        n_steps = int(rng.integers(150, 400))
        z = np.linspace(0.0, 1.0, n_steps)
        amplitude = 1.0 + 0.1 * rng.standard_normal(n_dofs)
        offset = 0.1 * rng.standard_normal(n_dofs)
        freq = 1.0 + 0.25 * np.arange(n_dofs)
        clean = amplitude * np.sin(2 * np.pi * freq * z[:, None] + 0.3 * np.arange(n_dofs)) + offset
        trajectories.append(clean + noise * rng.standard_normal(clean.shape))
        durations.append((n_steps - 1) / 200.0)
    return trajectories, durations


def random_promp(rng: np.random.Generator, n_dofs: int = 3, n_basis: int = 6) -> ProMP:
    size = n_dofs * n_basis
    factor = rng.standard_normal((size, size))
    return ProMP(
        rng.standard_normal(size),
        factor @ factor.T / size + 1e-3 * np.eye(size),
        n_dofs,
        n_basis,
        0.2,
        1.5,
    )


def test_basis_is_normalised_and_its_derivative_matches_finite_differences() -> None:
    z = np.linspace(-0.1, 1.1, 57)
    phi, dphi = rbf_basis(z, 9, 0.125), rbf_basis_derivative(z, 9, 0.125)
    centres = np.linspace(0, 1, 9)
    raw = np.exp(-0.5 * ((z[:, None] - centres) / 0.125) ** 2)
    np.testing.assert_allclose(phi, raw / raw.sum(axis=1, keepdims=True), atol=1e-12)
    np.testing.assert_allclose(phi.sum(axis=1), 1.0, atol=1e-12)
    step = 1e-6
    numeric = (rbf_basis(z + step, 9, 0.125) - rbf_basis(z - step, 9, 0.125)) / (2 * step)
    np.testing.assert_allclose(dphi, numeric, atol=1e-6)


def test_condition_matches_closed_form_gaussian_conditioning() -> None:
    rng = np.random.default_rng(7)
    promp = random_promp(rng)
    phase, observed = 0.37, np.array([0.4, -1.2, 0.9])
    factor = rng.standard_normal((3, 3))
    observation_cov = factor @ factor.T * 0.01 + 1e-3 * np.eye(3)

    # Joint Gaussian of (w, y) with y = Psi w + noise, Psi built from the explicit RBF formula.
    centres = np.linspace(0, 1, promp.n_basis)
    raw = np.exp(-0.5 * ((phase - centres) / promp.basis_width) ** 2)
    psi = np.zeros((3, promp.weight_mean.size))
    for dof in range(3):
        psi[dof, dof * promp.n_basis : (dof + 1) * promp.n_basis] = raw / raw.sum()
    size = promp.weight_mean.size
    joint_mean = np.concatenate([promp.weight_mean, psi @ promp.weight_mean])
    joint_cov = np.block(
        [
            [promp.weight_cov, promp.weight_cov @ psi.T],
            [psi @ promp.weight_cov, psi @ promp.weight_cov @ psi.T + observation_cov],
        ]
    )
    w, y = slice(0, size), slice(size, size + 3)
    gain = joint_cov[w, y] @ np.linalg.inv(joint_cov[y, y])
    expected_mean = joint_mean[w] + gain @ (observed - joint_mean[y])
    expected_cov = joint_cov[w, w] - gain @ joint_cov[y, w]

    conditioned = promp.condition(phase, observed, observation_cov)
    np.testing.assert_allclose(conditioned.weight_mean, expected_mean, atol=1e-9)
    np.testing.assert_allclose(conditioned.weight_cov, expected_cov, atol=1e-9)

    # Information form, a second independent oracle.
    noise_precision = np.linalg.inv(observation_cov)
    precision = np.linalg.inv(promp.weight_cov) + psi.T @ noise_precision @ psi
    info_cov = np.linalg.inv(precision)
    info_mean = info_cov @ (
        np.linalg.solve(promp.weight_cov, promp.weight_mean) + psi.T @ noise_precision @ observed
    )
    np.testing.assert_allclose(conditioned.weight_mean, info_mean, atol=1e-7)
    np.testing.assert_allclose(conditioned.weight_cov, info_cov, atol=1e-7)


def test_condition_accepts_scalar_and_diagonal_covariances() -> None:
    promp = random_promp(np.random.default_rng(3))
    full = promp.condition(0.5, [1.0, 2.0, 3.0], 0.01 * np.eye(3))
    for cov in (0.01, [0.01, 0.01, 0.01]):
        other = promp.condition(0.5, [1.0, 2.0, 3.0], cov)
        np.testing.assert_array_equal(other.weight_mean, full.weight_mean)
    with pytest.raises(PrimitiveError, match="covariance"):
        promp.condition(0.5, [1.0, 2.0, 3.0], np.eye(2))
    with pytest.raises(PrimitiveError, match="3 entries"):
        promp.condition(0.5, [1.0, 2.0], 0.01)


def test_learned_mean_reproduces_demonstration_mean() -> None:
    # Tolerance: RMSE < 5e-3 over the phase grid; per-sample noise 0.01, 20 demos, seed 11.
    rng = np.random.default_rng(11)
    trajectories, durations = noisy_sinusoids(rng, 20, 3, noise=0.01)
    promp = ProMP.fit(trajectories, durations, n_basis=20)
    grid = np.linspace(0, 1, 300)
    demo_mean = np.mean(
        [
            np.column_stack([np.interp(grid, np.linspace(0, 1, len(t)), t[:, d]) for d in range(3)])
            for t in trajectories
        ],
        axis=0,
    )
    rmse = np.sqrt(np.mean((promp.mean_position(grid) - demo_mean) ** 2))
    assert rmse < 5e-3, rmse
    assert promp.duration_s == pytest.approx(np.mean(durations))


def test_velocity_is_phase_derivative_over_duration() -> None:
    promp = random_promp(np.random.default_rng(5))
    z, step = np.linspace(0.05, 0.95, 19), 1e-6
    numeric = (promp.mean_position(z + step) - promp.mean_position(z - step)) / (2 * step)
    np.testing.assert_allclose(promp.mean_velocity(z), numeric / promp.duration_s, atol=1e-5)
    slower = dataclasses.replace(promp, duration_s=2 * promp.duration_s)
    np.testing.assert_allclose(slower.mean_velocity(z), promp.mean_velocity(z) / 2, atol=1e-12)


def test_sample_statistics_match_the_model() -> None:
    # Seed 2024, 20000 samples. Mean: within 4.5 standard errors per entry. Covariance: each entry
    # within 5 standard errors of the sample covariance (sd of s_ij ~ sqrt((s_ii s_jj + s_ij^2)/n)).
    rng = np.random.default_rng(2024)
    trajectories, durations = noisy_sinusoids(rng, 15, 2, noise=0.01)
    promp = ProMP.fit(trajectories, durations, n_basis=10)
    phases = np.array([0.0, 0.3, 0.71, 1.0])
    n_samples = 20000
    samples = promp.sample(rng, phases, n_samples)
    assert samples.shape == (n_samples, 4, 2)
    mean, cov = promp.mean_position(phases), promp.covariance_position(phases)
    standard_error = np.sqrt(np.einsum("tdd->td", cov) / n_samples)
    assert np.all(np.abs(samples.mean(axis=0) - mean) < 4.5 * standard_error)
    flat = samples.reshape(n_samples, -1)
    sample_cov = np.cov(flat, rowvar=False)
    variances = np.diag(sample_cov)
    entry_sd = np.sqrt((np.outer(variances, variances) + sample_cov**2) / n_samples)
    for t in range(4):
        block = slice(2 * t, 2 * t + 2)
        assert np.all(np.abs(sample_cov[block, block] - cov[t]) < 5 * entry_sd[block, block])
    single = promp.sample(np.random.default_rng(0), phases)
    assert single.shape == (4, 2)


def test_velocity_covariance_matches_sampled_velocities() -> None:
    # Seed 9, 20000 samples; finite-difference velocities, relative Frobenius error < 5%.
    rng = np.random.default_rng(9)
    promp = random_promp(rng, n_dofs=2, n_basis=5)
    step = 1e-5
    pair = promp.sample(rng, [0.4 - step, 0.4 + step], 20000)
    velocities = (pair[:, 1] - pair[:, 0]) / (2 * step) / promp.duration_s
    model = promp.covariance_velocity([0.4])[0]
    error = np.linalg.norm(np.cov(velocities, rowvar=False) - model) / np.linalg.norm(model)
    assert error < 0.05, error


def test_condition_on_start_makes_the_trajectory_start_there() -> None:
    rng = np.random.default_rng(1)
    trajectories, durations = noisy_sinusoids(rng, 12, 7, noise=0.005)
    promp = ProMP.fit(trajectories, durations)
    start = promp.mean_position([0.0])[0] + np.array([0.2, -0.1, 0.05, 0.3, -0.25, 0.0, 0.1])
    conditioned = promp.condition_on_start(start)
    np.testing.assert_allclose(conditioned.trajectory(50)[0], start, atol=1e-5)
    assert np.all(np.linalg.eigvalsh(conditioned.covariance_position([0.0])[0]) < 1e-8)
    samples = conditioned.sample(rng, [0.0], 200)
    np.testing.assert_allclose(samples[:, 0, :], np.broadcast_to(start, (200, 7)), atol=1e-3)
    # Unconditioned, the start differs by the offset (so the test above can fail).
    assert np.abs(promp.trajectory(50)[0] - start).max() > 0.1


def test_fit_rejects_bad_input() -> None:
    with pytest.raises(PrimitiveError, match="at least one"):
        ProMP.fit([], [])
    with pytest.raises(PrimitiveError, match="trajectory 1 has 2 DoFs"):
        ProMP.fit([np.zeros((10, 3)), np.zeros((10, 2))], [1.0, 1.0])
    with pytest.raises(PrimitiveError, match="durations"):
        ProMP.fit([np.zeros((10, 3))], [1.0, 2.0])
    with pytest.raises(PrimitiveError, match="n_steps >= 2"):
        ProMP.fit([np.zeros((1, 3))], [1.0])
    with pytest.raises(PrimitiveError, match="trajectory 0 has 3 samples for 20 basis"):
        ProMP.fit([np.zeros((3, 2))], [1.0], ridge=0.0)


def test_save_load_round_trips_exactly(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    trajectories, durations = noisy_sinusoids(rng, 6, 3, noise=0.01)
    promp = ProMP.fit(trajectories, durations, n_basis=8).condition_on_start([0.1, 0.2, 0.3])
    path = tmp_path / "reach.promp"
    promp.save(path)
    loaded = ProMP.load(path)
    assert not (tmp_path / "reach.promp.npz").exists()
    np.testing.assert_array_equal(loaded.weight_mean, promp.weight_mean)
    np.testing.assert_array_equal(loaded.weight_cov, promp.weight_cov)
    assert (loaded.n_dofs, loaded.n_basis, loaded.basis_width, loaded.duration_s) == (
        promp.n_dofs,
        promp.n_basis,
        promp.basis_width,
        promp.duration_s,
    )


def test_load_names_the_bad_file(tmp_path: Path) -> None:
    missing = tmp_path / "nothing.npz"
    with pytest.raises(PrimitiveError, match="nothing.npz"):
        ProMP.load(missing)
    path = tmp_path / "old.npz"
    ProMP.fit([np.zeros((5, 1))], [1.0], n_basis=3).save(path)
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    header = json.loads(str(arrays["header"]))
    header["version"] = 0
    arrays["header"] = np.array(json.dumps(header))
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)
    with pytest.raises(PrimitiveError, match=r"old\.npz.*version 0"):
        ProMP.load(path)


def test_ridge_shrinks_toward_the_demonstration_level_not_zero() -> None:
    # A strong ridge flattens the shape but must not pull a joint at -2.356 rad toward 0.
    trajectories, durations = noisy_sinusoids(np.random.default_rng(8), 5, 2, noise=0.0)
    shifted = [t - 2.356 for t in trajectories]
    for ridge in (0.0, 1e-2):
        base = ProMP.fit(trajectories, durations, ridge=ridge).trajectory(100)
        moved = ProMP.fit(shifted, durations, ridge=ridge).trajectory(100)
        np.testing.assert_allclose(moved, base - 2.356, atol=1e-9)


def test_conditioning_on_start_and_goal_meets_both() -> None:
    rng = np.random.default_rng(12)
    trajectories, durations = noisy_sinusoids(rng, 10, 7, noise=0.005)
    promp = ProMP.fit(trajectories, durations)
    start = promp.mean_position([0.0])[0] + 0.1
    goal = promp.mean_position([1.0])[0] - 0.1
    both = promp.condition_on_start(start).condition(1.0, goal, 0.0)
    path = both.trajectory(40)
    np.testing.assert_allclose(path[0], start, atol=1e-5)
    np.testing.assert_allclose(path[-1], goal, atol=1e-5)
    with pytest.raises(PrimitiveError, match="no variance"):
        both.condition_on_start(start + 0.1)  # phase 0 is already pinned
    # A noisy observation of a pinned start barely moves it (prior variance << 1e-4).
    np.testing.assert_allclose(
        both.condition_on_start(start + 0.1, 1e-4).trajectory(2)[0], start, atol=1e-3
    )


def test_condition_on_start_is_exact_where_the_demos_never_varied() -> None:
    # All demos start at the same pose, so little but cov_reg (1e-8) lets the start move: an
    # observation covariance of 1e-10 leaves part of the offset unmet; the default 0 meets it.
    rng = np.random.default_rng(13)
    trajectories, durations = noisy_sinusoids(rng, 10, 7, noise=0.0)
    pinned = [t - t[0] for t in trajectories]
    promp = ProMP.fit(pinned, durations)
    start = np.full(7, 0.05)
    np.testing.assert_allclose(promp.condition_on_start(start).trajectory(30)[0], start, atol=1e-8)
    loose = promp.condition_on_start(start, 1e-10).trajectory(30)[0]
    assert np.abs(loose - start).max() > 1e-5


def test_bad_conditioning_and_sampling_input_is_named() -> None:
    promp = random_promp(np.random.default_rng(3))
    for phase in (float("nan"), -0.1, 1.5):
        with pytest.raises(PrimitiveError, match="phase must be in"):
            promp.condition(phase, [1.0, 2.0, 3.0], 0.01)
    with pytest.raises(PrimitiveError, match="positive semi-definite"):
        promp.condition(0.5, [1.0, 2.0, 3.0], -1.0)  # was reported as "no variance"
    with pytest.raises(PrimitiveError, match="symmetric"):
        promp.condition(0.5, [1.0, 2.0, 3.0], np.triu(np.ones((3, 3))))
    with pytest.raises(PrimitiveError, match="n_samples"):
        promp.sample(np.random.default_rng(0), [0.5], -1)
    assert promp.sample(np.random.default_rng(0), [0.5], 0).shape == (0, 1, 3)
