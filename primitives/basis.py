"""Normalised Gaussian radial basis functions over the phase in [0, 1] (Paraschos et al.).

``n_basis`` Gaussians with centres ``linspace(0, 1, n_basis)`` and standard deviation
``basis_width`` (phase units), normalised to sum to one at every phase, so that constant weights
give a constant trajectory.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from primitives.errors import PrimitiveError


def _phases(phases: ArrayLike) -> NDArray[np.float64]:
    z = np.atleast_1d(np.asarray(phases, dtype=float))
    if z.ndim != 1:
        raise PrimitiveError(f"phases must be a scalar or a 1-D array, got shape {z.shape}")
    return z


def _raw_rbf(
    phases: ArrayLike, n_basis: int, basis_width: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    z = _phases(phases)
    centres = np.linspace(0.0, 1.0, n_basis) if n_basis > 1 else np.array([0.5])
    offset = z[:, None] - centres[None, :]
    exponent = -0.5 * (offset / basis_width) ** 2
    # Shifting by the row maximum cancels in the normalisation and avoids 0/0 far outside [0, 1].
    return np.exp(exponent - exponent.max(axis=1, keepdims=True)), offset


def rbf_basis(phases: ArrayLike, n_basis: int, basis_width: float) -> NDArray[np.float64]:
    """Normalised Gaussian RBFs.

    Args:
        phases: (n_phases,) phases, usually in [0, 1].
        n_basis: number of basis functions (centres ``linspace(0, 1, n_basis)``).
        basis_width: standard deviation of each RBF in phase units.

    Returns:
        (n_phases, n_basis) basis values; each row sums to one.
    """
    raw, _ = _raw_rbf(phases, n_basis, basis_width)
    return raw / raw.sum(axis=1, keepdims=True)


def rbf_basis_derivative(
    phases: ArrayLike, n_basis: int, basis_width: float
) -> NDArray[np.float64]:
    """Phase derivatives of the normalised Gaussian RBFs of :func:`rbf_basis`.

    Args:
        phases: (n_phases,) phases.
        n_basis: number of basis functions.
        basis_width: standard deviation of each RBF in phase units.

    Returns:
        (n_phases, n_basis) derivatives with respect to the phase; each row sums to zero.
    """
    raw, offset = _raw_rbf(phases, n_basis, basis_width)
    raw_derivative = -raw * offset / basis_width**2
    total = raw.sum(axis=1, keepdims=True)
    phi = raw / total
    return raw_derivative / total - phi * raw_derivative.sum(axis=1, keepdims=True) / total
