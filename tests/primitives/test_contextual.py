"""Contextual ProMPs: the joint Gaussian of weights and context, conditioning, fitting, files."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from primitives.basis import rbf_basis
from primitives.contextual import ContextualProMP, condition_on_context
from primitives.errors import PrimitiveError
from primitives.promp import ProMP


def random_contextual(
    rng: np.random.Generator, n_dofs: int = 3, n_basis: int = 6, n_context: int = 2
) -> ContextualProMP:
    """A ContextualProMP with a random positive definite joint covariance."""
    size = n_dofs * n_basis + n_context
    factor = rng.standard_normal((size, size))
    joint = factor @ factor.T / size + 1e-3 * np.eye(size)
    mean = rng.standard_normal(size)
    w = slice(0, n_dofs * n_basis)
    c = slice(n_dofs * n_basis, size)
    promp = ProMP(mean[w], joint[w, w], n_dofs, n_basis, 0.2, 1.5)
    return ContextualProMP(promp, mean[c], joint[c, c], joint[w, c])


def explicit_psi(promp: ProMP, phase: float) -> np.ndarray:
    """(n_dofs, n_weights) block-diagonal basis matrix from the explicit RBF formula."""
    centres = np.linspace(0, 1, promp.n_basis)
    raw = np.exp(-0.5 * ((phase - centres) / promp.basis_width) ** 2)
    psi = np.zeros((promp.n_dofs, promp.weight_mean.size))
    for dof in range(promp.n_dofs):
        psi[dof, dof * promp.n_basis : (dof + 1) * promp.n_basis] = raw / raw.sum()
    return psi


def joint_mean(model: ContextualProMP) -> np.ndarray:
    """(n_weights + n_context,) mean of the joint Gaussian of ``[w; c]``."""
    return np.concatenate([model.promp.weight_mean, model.context_mean])


def joint_cov(model: ContextualProMP) -> np.ndarray:
    """(n_weights + n_context, n_weights + n_context) covariance of ``[w; c]``."""
    return np.block(
        [[model.promp.weight_cov, model.cross_cov], [model.cross_cov.T, model.context_cov]]
    )


def explicit_conditioning(
    mean: np.ndarray, cov: np.ndarray, matrix: np.ndarray, observed: np.ndarray, noise: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Condition N(mean, cov) on ``matrix @ x + e = observed``, e ~ N(0, noise), by inversion."""
    gain = cov @ matrix.T @ np.linalg.inv(matrix @ cov @ matrix.T + noise)
    return mean + gain @ (observed - matrix @ mean), cov - gain @ matrix @ cov


def test_condition_on_context_satisfies_the_chain_rule_of_scipy_densities() -> None:
    # log N([w; c]) = log N_c(c) + log N_w|c(w) for every w: only the true conditional passes.
    rng = np.random.default_rng(21)
    model = random_contextual(rng)
    context = model.context_mean + np.array([0.7, -0.4])
    conditioned = model.condition_on_context(context)
    joint = multivariate_normal(joint_mean(model), joint_cov(model))
    marginal = multivariate_normal(model.context_mean, model.context_cov)
    given = multivariate_normal(conditioned.weight_mean, conditioned.weight_cov)
    for w in rng.multivariate_normal(conditioned.weight_mean, conditioned.weight_cov, size=5):
        expected = joint.logpdf(np.concatenate([w, context])) - marginal.logpdf(context)
        assert given.logpdf(w) == pytest.approx(expected, abs=1e-7)
    assert (conditioned.n_dofs, conditioned.n_basis, conditioned.duration_s) == (3, 6, 1.5)


def test_noisy_context_matches_the_information_form() -> None:
    # c observed through y = c + e, e ~ N(0, R): the conditional of w given y from the precision
    # matrix of the joint (w, y), an oracle independent of the gain formula.
    rng = np.random.default_rng(22)
    model = random_contextual(rng, n_context=3)
    factor = rng.standard_normal((3, 3))
    noise = 0.05 * factor @ factor.T + 0.01 * np.eye(3)
    observed = model.context_mean + np.array([0.2, 0.5, -0.3])
    observed_cov = joint_cov(model)
    n_w = model.promp.weight_mean.size
    observed_cov[n_w:, n_w:] += noise
    precision = np.linalg.inv(observed_cov)
    expected_cov = np.linalg.inv(precision[:n_w, :n_w])
    expected_mean = model.promp.weight_mean - expected_cov @ precision[:n_w, n_w:] @ (
        observed - model.context_mean
    )
    conditioned = model.condition_on_context(observed, noise)
    np.testing.assert_allclose(conditioned.weight_mean, expected_mean, atol=1e-7)
    np.testing.assert_allclose(conditioned.weight_cov, expected_cov, atol=1e-7)


def test_context_and_start_conditioning_commute_and_match_joint_conditioning() -> None:
    rng = np.random.default_rng(23)
    model = random_contextual(rng)
    start = model.promp.mean_position([0.0])[0] + np.array([0.3, -0.2, 0.1])
    context = model.context_mean + np.array([-0.5, 0.25])
    # Oracle: the explicit joint Gaussian of (w, c) observed through [[Psi(0), 0], [0, I]].
    n_w = model.promp.weight_mean.size
    matrix = np.zeros((5, n_w + 2))
    matrix[:3, :n_w] = explicit_psi(model.promp, 0.0)
    matrix[3:, n_w:] = np.eye(2)
    mean, cov = explicit_conditioning(
        joint_mean(model),
        joint_cov(model),
        matrix,
        np.concatenate([start, context]),
        np.zeros((5, 5)),
    )
    context_first = model.condition_on_context(context).condition_on_start(start)
    start_first = model.condition_on_start(start).condition_on_context(context)
    for promp in (context_first, start_first):
        np.testing.assert_allclose(promp.weight_mean, mean[:n_w], atol=1e-8)
        np.testing.assert_allclose(promp.weight_cov, cov[:n_w, :n_w], atol=1e-8)
        np.testing.assert_allclose(promp.trajectory(5)[0], start, atol=1e-8)


def test_via_point_conditioning_updates_the_whole_joint() -> None:
    rng = np.random.default_rng(24)
    model = random_contextual(rng)
    phase, position = 0.6, np.array([0.5, -1.0, 0.2])
    factor = rng.standard_normal((3, 3))
    noise = 0.01 * factor @ factor.T + 1e-3 * np.eye(3)
    n_w = model.promp.weight_mean.size
    matrix = np.hstack([explicit_psi(model.promp, phase), np.zeros((3, 2))])
    mean, cov = explicit_conditioning(joint_mean(model), joint_cov(model), matrix, position, noise)
    conditioned = model.condition(phase, position, noise)
    np.testing.assert_allclose(joint_mean(conditioned), mean, atol=1e-9)
    np.testing.assert_allclose(joint_cov(conditioned), cov, atol=1e-9)
    np.testing.assert_allclose(joint_cov(conditioned), joint_cov(conditioned).T, atol=0)
    assert conditioned.promp.weight_mean.shape == (n_w,)


def synthetic_demos(
    rng: np.random.Generator, n_demos: int, true_map: np.ndarray, noise_sd: float
) -> tuple[list[np.ndarray], list[float], np.ndarray, np.ndarray]:
    """Trajectories Phi(z) w_i with w_i = base + true_map c_i + N(0, noise_sd^2 I)."""
    n_weights, n_context = true_map.shape
    n_basis = n_weights // 2
    base = rng.standard_normal(n_weights)
    contexts = rng.uniform(-0.08, 0.08, (n_demos, n_context))
    trajectories, durations = [], []
    for context in contexts:
        weights = base + true_map @ context + noise_sd * rng.standard_normal(n_weights)
        n_steps = int(rng.integers(120, 300))
        phi = rbf_basis(np.linspace(0, 1, n_steps), n_basis, 1.0 / (n_basis - 1))
        trajectories.append(phi @ weights.reshape(2, n_basis).T)
        durations.append((n_steps - 1) / 100.0)
    return trajectories, durations, contexts, base


def test_fit_recovers_a_known_linear_context_map() -> None:
    # Seed 31, 400 demos, 2 DoFs x 8 basis functions, contexts U(-8 cm, 8 cm)^2, weight noise
    # sd 0.01. The regression slope of each weight has sd noise / (context sd sqrt(n)) =
    # 0.01 / (0.046 * 20) = 0.011; tolerance 5 sd. The residual variance: within 15 %.
    rng = np.random.default_rng(31)
    true_map = rng.uniform(-3.0, 3.0, (16, 2))
    trajectories, durations, contexts, base = synthetic_demos(rng, 400, true_map, 0.01)
    model = ContextualProMP.fit(trajectories, durations, contexts, n_basis=8, ridge=1e-10)
    gain = model.cross_cov @ np.linalg.inv(model.context_cov)
    slope_sd = 0.01 / (0.16 / np.sqrt(12) * np.sqrt(400))
    assert np.abs(gain - true_map).max() < 5 * slope_sd
    unseen = np.array([0.05, -0.07])
    conditioned = model.condition_on_context(unseen)
    truth = base + true_map @ unseen
    np.testing.assert_allclose(conditioned.weight_mean, truth, atol=0.01)
    residual_variance = np.diag(conditioned.weight_cov) - 1e-8
    np.testing.assert_allclose(residual_variance, 0.01**2, rtol=0.15)
    # Without the context, the weights spread over the whole context range instead.
    assert np.diag(model.promp.weight_cov).mean() > 10 * residual_variance.mean()


def test_marginal_is_exactly_the_promp_fit() -> None:
    rng = np.random.default_rng(32)
    trajectories, durations, contexts, _ = synthetic_demos(rng, 12, np.ones((16, 3)), 0.05)
    model = ContextualProMP.fit(trajectories, durations, contexts, n_basis=8, cov_reg=1e-4)
    plain = ProMP.fit(trajectories, durations, n_basis=8, cov_reg=1e-4)
    np.testing.assert_array_equal(model.promp.weight_mean, plain.weight_mean)
    np.testing.assert_array_equal(model.promp.weight_cov, plain.weight_cov)
    assert model.promp.duration_s == plain.duration_s
    np.testing.assert_allclose(model.context_mean, contexts.mean(axis=0), atol=1e-15)
    np.testing.assert_allclose(
        model.context_cov, np.cov(contexts, rowvar=False) + 1e-8 * np.eye(3), atol=1e-15
    )


def test_context_reg_is_a_ridge_on_the_regression() -> None:
    # With two demonstrations the unregularised regression is exact; a context_reg as large as
    # the context variance halves the slope along a one-dimensional context.
    trajectories = [np.zeros((50, 1)), np.ones((50, 1))]
    contexts = np.array([[0.0], [0.1]])
    variance = np.var(contexts, ddof=1)
    for reg, slope in ((1e-12, 10.0), (variance, 5.0)):
        model = ContextualProMP.fit(trajectories, [1.0, 1.0], contexts, n_basis=4, context_reg=reg)
        mean = model.condition_on_context([0.15]).trajectory(10)
        np.testing.assert_allclose(mean, 0.5 + slope * 0.1, atol=1e-6)


def test_bad_contexts_are_named() -> None:
    rng = np.random.default_rng(33)
    model = random_contextual(rng)
    with pytest.raises(PrimitiveError, match="2 finite numbers"):
        model.condition_on_context([1.0, 2.0, 3.0])
    with pytest.raises(PrimitiveError, match="2 finite numbers"):
        model.condition_on_context([1.0, np.nan])
    trajectories, durations, contexts, _ = synthetic_demos(rng, 3, np.ones((16, 2)), 0.01)
    with pytest.raises(PrimitiveError, match="3 trajectories but 2 contexts"):
        ContextualProMP.fit(trajectories, durations, contexts[:2], n_basis=8)
    with pytest.raises(PrimitiveError, match="non-finite"):
        ContextualProMP.fit(trajectories, durations, contexts * np.nan, n_basis=8)
    # One demonstration without a regulariser: nothing to regress on.
    single = ContextualProMP.fit(trajectories[:1], durations[:1], contexts[:1], context_reg=0.0)
    with pytest.raises(PrimitiveError, match="singular"):
        single.condition_on_context(contexts[0])
    with pytest.raises(PrimitiveError, match="cross_cov"):
        ContextualProMP(model.promp, model.context_mean, model.context_cov, np.zeros((3, 2)))


def test_one_demonstration_conditions_to_its_mean() -> None:
    rng = np.random.default_rng(34)
    trajectories, durations, contexts, _ = synthetic_demos(rng, 1, np.ones((16, 2)), 0.01)
    model = ContextualProMP.fit(trajectories, durations, contexts, n_basis=8)
    conditioned = model.condition_on_context(contexts[0] + 0.3)
    np.testing.assert_array_equal(conditioned.weight_mean, model.promp.weight_mean)


def test_condition_on_context_helper_matches_explicit_inversion() -> None:
    rng = np.random.default_rng(36)
    factor = rng.standard_normal((6, 6))
    joint = factor @ factor.T + 0.1 * np.eye(6)
    mean = rng.standard_normal(6)
    observed = rng.standard_normal(2)
    got_mean, got_cov = condition_on_context(
        mean[:4], joint[:4, :4], joint[:4, 4:], mean[4:], joint[4:, 4:], observed, 0.0
    )
    matrix = np.hstack([np.zeros((2, 4)), np.eye(2)])
    expected_mean, expected_cov = explicit_conditioning(
        mean, joint, matrix, observed, np.zeros((2, 2))
    )
    np.testing.assert_allclose(got_mean, expected_mean[:4], atol=1e-10)
    np.testing.assert_allclose(got_cov, expected_cov[:4, :4], atol=1e-10)
