"""Small array helpers shared by the primitives modules."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from primitives.errors import PrimitiveError


def frozen_array(value: ArrayLike) -> NDArray[np.float64]:
    """A read-only float copy of ``value``, so frozen dataclasses holding arrays stay immutable."""
    array = np.array(value, dtype=float)
    array.setflags(write=False)
    return array


def as_cov(cov: ArrayLike, n_dofs: int, what: str) -> NDArray[np.float64]:
    """A scalar (times identity), (n_dofs,) variances or (n_dofs, n_dofs) as a covariance matrix.

    Raises:
        PrimitiveError: naming ``what`` if the shape fits none of these.
    """
    matrix = np.asarray(cov, dtype=float)
    if matrix.ndim == 0:
        matrix = np.eye(n_dofs) * float(matrix)
    elif matrix.shape == (n_dofs,):
        matrix = np.diag(matrix)
    if matrix.shape != (n_dofs, n_dofs):
        raise PrimitiveError(
            f"{what}: covariance must be a scalar, ({n_dofs},) or ({n_dofs}, {n_dofs}), "
            f"got shape {matrix.shape}"
        )
    if not np.all(np.isfinite(matrix)) or not np.allclose(matrix, matrix.T):
        raise PrimitiveError(f"{what}: covariance must be finite and symmetric, got {matrix}")
    eigenvalues = np.linalg.eigvalsh(matrix)
    if eigenvalues[0] < -1e-12 * max(abs(eigenvalues[-1]), 1.0):
        raise PrimitiveError(
            f"{what}: covariance must be positive semi-definite (smallest eigenvalue "
            f"{eigenvalues[0]:.3g})"
        )
    return matrix


def is_positive_definite(matrix: NDArray[np.float64]) -> bool:
    """Whether a symmetric matrix's smallest eigenvalue exceeds 1e-12 times its largest.

    The test used before solving with an innovation covariance: below it the solve would amplify
    rounding into the result.
    """
    eigenvalues = np.linalg.eigvalsh(matrix)
    return bool(eigenvalues[0] > 1e-12 * max(eigenvalues[-1], 1e-300))
