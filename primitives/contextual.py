"""Contextual ProMPs: a joint Gaussian of a ProMP's weights and a context vector.

A primitive that acts on an object (``pick_near`` on the near stone, ``take_board`` on the
presented board) moves differently for every pose of that object. Demonstrated across randomised
poses, each demonstration ``i`` gives its basis weights ``w_i`` (the ridge fit of
:meth:`ProMP.fit`) and the context ``c_i`` observed when it started, e.g. the object's
``(x, y)`` or ``(x, y, yaw)``. Their joint Gaussian

    [w; c] ~ N([mu_w; mu_c], [[S_ww, S_wc], [S_cw, S_cc]])

is the sample mean and covariance (``ddof=1``) of the pairs, with ``cov_reg * I`` added to
``S_ww`` (as in :meth:`ProMP.fit`) and ``context_reg * I`` to ``S_cc`` (a ridge on the
regression of the weights on the context). Its marginal over ``w`` is therefore exactly the
ProMP that :meth:`ProMP.fit` learns from the same demonstrations.

Observing the context is Gaussian conditioning, as for a via-point
(:meth:`ContextualProMP.condition_on_context`):

    mu_w|c = mu_w + S_wc (S_cc + S_obs)^-1 (c - mu_c),   S_ww|c = S_ww - S_wc (S_cc + S_obs)^-1 S_cw

i.e. the ridge regression of the weights on the context, with the residual covariance. The result
is an ordinary :class:`ProMP`, which the start-state and end conditioning of the executor then
act on unchanged. The conditioned mean is affine in the context and its covariance does not
depend on it, so a plan conditioned on start and context stays affine in both. Conditioning on a
via-point first (:meth:`ContextualProMP.condition`) and on the context afterwards gives the same
ProMP as the other order (Gaussian conditioning commutes).

A library keeps a contextual primitive's joint statistics in its own file
(:class:`primitives.primitive.PrimitiveContext`, :mod:`primitives.library`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from primitives._arrays import as_cov, frozen_array, is_positive_definite
from primitives.errors import PrimitiveError
from primitives.promp import ProMP, weight_gaussian


def sample_statistics(
    samples: ArrayLike, reg: float, what: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean and sample covariance (``ddof=1``; zero for one sample) plus ``reg * I``.

    Args:
        samples: (n, k) samples, or (n,) for k = 1.
        reg: added to the diagonal, >= 0.
        what: named in error messages.

    Returns:
        (k,) mean and (k, k) covariance.

    Raises:
        PrimitiveError: no samples, non-finite values or a negative ``reg``.
    """
    values = np.asarray(samples, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    if values.ndim != 2 or values.shape[0] < 1 or values.shape[1] < 1:
        raise PrimitiveError(f"{what}: need (n_demos >= 1, n_context >= 1), got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise PrimitiveError(f"{what}: non-finite values")
    if not reg >= 0:
        raise PrimitiveError(f"{what}: the regulariser must be >= 0, got {reg}")
    return weight_gaussian(values, reg)


def cross_covariance(first: ArrayLike, second: ArrayLike) -> NDArray[np.float64]:
    """Sample cross-covariance ``Cov[a, b]`` (``ddof=1``; zero for one sample).

    Args:
        first: (n, p) samples of ``a``.
        second: (n, q) samples of ``b``, paired with ``first``.

    Returns:
        (p, q) cross-covariance.
    """
    a = np.asarray(first, dtype=float)
    b = np.asarray(second, dtype=float)
    if len(a) < 2:
        return np.zeros((a.shape[1], b.shape[1]))
    return (a - a.mean(axis=0)).T @ (b - b.mean(axis=0)) / (len(a) - 1)


def condition_on_context(
    mean: NDArray[np.float64],
    cov: NDArray[np.float64],
    cross_cov: NDArray[np.float64],
    context_mean: NDArray[np.float64],
    context_cov: NDArray[np.float64],
    context: ArrayLike,
    observation_cov: ArrayLike = 0.0,
    what: str = "condition_on_context",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Condition ``x`` of a joint Gaussian of ``(x, c)`` on an observed context.

    ``K = S_xc (S_cc + S_obs)^-1``, ``mean' = mean + K (c - mu_c)``, ``cov' = cov - K S_cx``.

    Args:
        mean: (p,) mean of ``x``.
        cov: (p, p) covariance of ``x``.
        cross_cov: (p, k) ``Cov[x, c]``.
        context_mean: (k,) mean of ``c``.
        context_cov: (k, k) covariance of ``c``.
        context: (k,) the observed context.
        observation_cov: noise of the observation: scalar, (k,) or (k, k); default exact.
        what: named in error messages.

    Returns:
        The conditional (p,) mean and (p, p) covariance.

    Raises:
        PrimitiveError: a context of the wrong size or non-finite, or a singular innovation.
    """
    k = context_mean.size
    observed = np.asarray(context, dtype=float).reshape(-1)
    if observed.shape != (k,) or not np.all(np.isfinite(observed)):
        raise PrimitiveError(
            f"{what}: the context must be {k} finite numbers, got {np.asarray(context)!r}"
        )
    innovation = context_cov + as_cov(observation_cov, k, what)
    if not is_positive_definite(innovation):
        raise PrimitiveError(
            f"{what}: the context covariance is singular (fit with context_reg > 0, or pass an "
            "observation covariance > 0)"
        )
    gain = np.linalg.solve(innovation, cross_cov.T).T
    conditioned_cov = cov - gain @ cross_cov.T
    return mean + gain @ (observed - context_mean), 0.5 * (conditioned_cov + conditioned_cov.T)


@dataclass(frozen=True, slots=True, eq=False)
class ContextualProMP:
    """The joint Gaussian of a ProMP's weights and a context vector (see the module docstring).

    Args:
        promp: the marginal over the weights (``mu_w``, ``S_ww``, basis and duration).
        context_mean: (n_context,) ``mu_c``.
        context_cov: (n_context, n_context) ``S_cc``, positive definite.
        cross_cov: (n_weights, n_context) ``S_wc = Cov[w, c]``.
    """

    promp: ProMP
    context_mean: NDArray[np.float64]
    context_cov: NDArray[np.float64]
    cross_cov: NDArray[np.float64]

    def __post_init__(self) -> None:
        mean = frozen_array(self.context_mean)
        cov = frozen_array(self.context_cov)
        cross = frozen_array(self.cross_cov)
        k = mean.size
        size = self.promp.weight_mean.size
        if mean.shape != (k,) or k < 1 or cov.shape != (k, k) or cross.shape != (size, k):
            raise PrimitiveError(
                f"ContextualProMP over {size} weights needs context_mean (k,), context_cov (k, k) "
                f"and cross_cov ({size}, k) with k >= 1, got {mean.shape}, {cov.shape} and "
                f"{cross.shape}"
            )
        if not (np.all(np.isfinite(cov)) and np.all(np.isfinite(cross))):
            raise PrimitiveError("ContextualProMP: the context statistics must be finite")
        object.__setattr__(self, "context_mean", mean)
        object.__setattr__(self, "context_cov", cov)
        object.__setattr__(self, "cross_cov", cross)

    @classmethod
    def fit(
        cls,
        trajectories: Sequence[ArrayLike],
        durations_s: Sequence[float],
        contexts: ArrayLike,
        *,
        n_basis: int = 20,
        ridge: float = 1e-8,
        cov_reg: float = 1e-8,
        width_factor: float = 1.0,
        context_reg: float = 1e-8,
    ) -> ContextualProMP:
        """Learn the joint Gaussian from demonstrations and the context each was recorded in.

        Args:
            trajectories: demonstrations, each (n_steps_i, n_dofs) (see :meth:`ProMP.fit`).
            durations_s: (n_demos,) each demonstration's duration.
            contexts: (n_demos, n_context) the context of each demonstration.
            n_basis: basis functions per DoF.
            ridge: ridge regulariser of the per-demonstration weights.
            cov_reg: added to the diagonal of the weight covariance.
            width_factor: RBF standard deviation in units of the centre spacing.
            context_reg: added to the diagonal of the context covariance (the ridge of the
                regression of the weights on the context, in the context's squared units).

        Returns:
            The joint Gaussian; its ``promp`` equals ``ProMP.fit`` of the same demonstrations.

        Raises:
            PrimitiveError: bad demonstrations (as :meth:`ProMP.fit`), or contexts that are not
                one finite vector per demonstration.
        """
        promp, weights = ProMP.fit_with_weights(
            trajectories,
            durations_s,
            n_basis=n_basis,
            ridge=ridge,
            cov_reg=cov_reg,
            width_factor=width_factor,
        )
        values = np.asarray(contexts, dtype=float)
        if values.ndim == 1:
            values = values[:, None]
        if values.shape[0] != len(weights):
            raise PrimitiveError(
                f"ContextualProMP.fit: {len(weights)} trajectories but {values.shape[0]} contexts"
            )
        context_mean, context_cov = sample_statistics(values, context_reg, "ContextualProMP.fit")
        return cls(promp, context_mean, context_cov, cross_covariance(weights, values))

    def condition_on_context(self, context: ArrayLike, context_cov: ArrayLike = 0.0) -> ProMP:
        """The ProMP of the weights given an observed context (Gaussian conditioning).

        Args:
            context: (n_context,) the observed context.
            context_cov: observation noise (scalar, (n_context,) or (n_context, n_context));
                default 0, exact.

        Returns:
            A ProMP with the same basis and duration.

        Raises:
            PrimitiveError: a context of the wrong size, or a singular context covariance.
        """
        promp = self.promp
        mean, cov = condition_on_context(
            promp.weight_mean,
            promp.weight_cov,
            self.cross_cov,
            self.context_mean,
            self.context_cov,
            context,
            context_cov,
        )
        return ProMP(mean, cov, promp.n_dofs, promp.n_basis, promp.basis_width, promp.duration_s)

    def condition(
        self, phase: float, position: ArrayLike, position_cov: ArrayLike
    ) -> ContextualProMP:
        """Condition the joint Gaussian on a via-point of the movement.

        The weights update as in :meth:`ProMP.condition`; with ``Psi`` the basis matrix at
        ``phase`` and ``K_c = S_cw Psi^T (position_cov + Psi S_ww Psi^T)^-1``, the context's
        mean becomes ``mu_c + K_c (position - Psi mu_w)``, its covariance ``S_cc - K_c Psi S_wc``
        and the cross-covariance ``S_wc - K_w Psi S_wc``.

        Args:
            phase: the via-point's phase.
            position: (n_dofs,) observed position.
            position_cov: observation covariance (scalar, (n_dofs,) or (n_dofs, n_dofs)).

        Returns:
            The conditioned joint Gaussian.
        """
        promp = self.promp
        conditioned = promp.condition(phase, position, position_cov)
        phi = promp.basis([phase])[0]
        n_dofs, n_basis = promp.n_dofs, promp.n_basis
        size = promp.weight_mean.size
        # Psi S_wc, (n_dofs, k); S_ww Psi^T, (n_weights, n_dofs); both without building Psi.
        psi_cross = np.einsum("dbk,b->dk", self.cross_cov.reshape(n_dofs, n_basis, -1), phi)
        weight_cross = promp.weight_cov.reshape(size, n_dofs, n_basis) @ phi
        innovation = weight_cross.T.reshape(n_dofs, n_dofs, n_basis) @ phi
        innovation = innovation + as_cov(position_cov, n_dofs, "condition")
        target = np.asarray(position, dtype=float).reshape(-1)
        residual = target - promp.weight_mean.reshape(n_dofs, n_basis) @ phi
        context_gain = np.linalg.solve(innovation, psi_cross).T  # (k, n_dofs)
        weight_gain = np.linalg.solve(innovation, weight_cross.T).T  # (n_weights, n_dofs)
        context_cov = self.context_cov - context_gain @ psi_cross
        return ContextualProMP(
            conditioned,
            self.context_mean + context_gain @ residual,
            0.5 * (context_cov + context_cov.T),
            self.cross_cov - weight_gain @ psi_cross,
        )

    def condition_on_start(self, qpos: ArrayLike, cov: ArrayLike = 0.0) -> ContextualProMP:
        """:meth:`condition` at phase 0 (see :meth:`ProMP.condition_on_start`)."""
        return self.condition(0.0, qpos, cov)
