"""Probabilistic movement primitives (ProMPs, Paraschos et al., NIPS 2013).

A ProMP is a Gaussian over the weights ``w`` of a basis-function model of all DoFs jointly:
the position at phase ``z`` is ``y(z) = Psi(z) w`` with ``Psi(z)`` block-diagonal, one block of
normalised radial basis functions per DoF, and ``w ~ N(weight_mean, weight_cov)`` with a full
covariance across DoFs (so joints are coupled). The phase runs over [0, 1] for the whole movement;
a demonstration of ``n`` samples gets phases ``linspace(0, 1, n)``, which normalises
demonstrations of different durations. Velocities are ``dy/dt = (dPsi/dz) w / duration_s``.

Basis (:mod:`primitives.basis`): ``n_basis`` Gaussian RBFs with centres ``linspace(0, 1, n_basis)``
and standard deviation ``basis_width`` (phase units), normalised to sum to one at every phase;
constants are therefore represented exactly and no separate constant or linear term is used.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from primitives._arrays import as_cov, frozen_array, is_positive_definite
from primitives._npzio import read_npz, write_npz
from primitives.basis import rbf_basis, rbf_basis_derivative
from primitives.errors import PrimitiveError

FILE_FORMAT = "mpgrammar.promp"
FILE_VERSION = 1


@dataclass(frozen=True, slots=True, eq=False)
class ProMP:
    """A Gaussian over basis weights of all DoFs jointly.

    Args:
        weight_mean: (n_dofs * n_basis,) mean weights, DoF-major (``reshape(n_dofs, n_basis)``).
        weight_cov: (n_dofs * n_basis, n_dofs * n_basis) weight covariance.
        n_dofs: number of DoFs (7 for the arm, 1 for the gripper).
        n_basis: basis functions per DoF.
        basis_width: standard deviation of each RBF in phase units.
        duration_s: duration of the movement in seconds (phase 1 is reached at ``duration_s``).
    """

    weight_mean: NDArray[np.float64]
    weight_cov: NDArray[np.float64]
    n_dofs: int
    n_basis: int
    basis_width: float
    duration_s: float

    def __post_init__(self) -> None:
        size = self.n_dofs * self.n_basis
        if self.n_dofs < 1 or self.n_basis < 1:
            raise PrimitiveError(
                f"ProMP needs n_dofs, n_basis >= 1, got {self.n_dofs}, {self.n_basis}"
            )
        mean = frozen_array(self.weight_mean)
        cov = frozen_array(self.weight_cov)
        if mean.shape != (size,) or cov.shape != (size, size):
            raise PrimitiveError(
                f"ProMP with {self.n_dofs} DoFs x {self.n_basis} basis functions needs weight_mean "
                f"({size},) and weight_cov ({size}, {size}), got {mean.shape} and {cov.shape}"
            )
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
            raise PrimitiveError("ProMP weights must be finite")
        if not (self.basis_width > 0 and self.duration_s > 0):
            raise PrimitiveError(
                f"ProMP needs basis_width > 0 and duration_s > 0, got {self.basis_width}, "
                f"{self.duration_s}"
            )
        object.__setattr__(self, "weight_mean", mean)
        object.__setattr__(self, "weight_cov", cov)

    @classmethod
    def fit(
        cls,
        trajectories: Sequence[ArrayLike],
        durations_s: Sequence[float],
        *,
        n_basis: int = 20,
        ridge: float = 1e-8,
        cov_reg: float = 1e-8,
        width_factor: float = 1.0,
    ) -> ProMP:
        """Learn a ProMP from demonstrations of different lengths and durations.

        Each demonstration's weights minimise, per DoF,
        ``|y - Phi w|^2 / n + ridge |w - mean(y)|^2``: the ``1 / n`` makes ``ridge`` independent of
        the sampling rate, and the shrinkage is toward the demonstration's mean level rather than
        toward zero (joint angles are far from zero; as the basis sums to one, a constant weight
        vector is a constant trajectory, so only the shape is penalised). The weight mean is
        their average and the weight covariance their sample covariance (zero for one
        demonstration) plus ``cov_reg * I``.

        Args:
            trajectories: demonstrations, each (n_steps_i, n_dofs) with n_steps_i >= 2, sampled
                uniformly in time; a 1-D array is taken as one DoF.
            durations_s: (n_demos,) each demonstration's duration; the ProMP's ``duration_s``
                is their mean.
            n_basis: basis functions per DoF.
            ridge: ridge regulariser of the per-demonstration weights.
            cov_reg: added to the diagonal of the weight covariance.
            width_factor: RBF standard deviation in units of the centre spacing.

        Returns:
            The learned ProMP.

        Raises:
            PrimitiveError: on empty input, mismatched DoFs or non-finite values.
        """
        return cls.fit_with_weights(
            trajectories,
            durations_s,
            n_basis=n_basis,
            ridge=ridge,
            cov_reg=cov_reg,
            width_factor=width_factor,
        )[0]

    @classmethod
    def fit_with_weights(
        cls,
        trajectories: Sequence[ArrayLike],
        durations_s: Sequence[float],
        *,
        n_basis: int = 20,
        ridge: float = 1e-8,
        cov_reg: float = 1e-8,
        width_factor: float = 1.0,
    ) -> tuple[ProMP, NDArray[np.float64]]:
        """:meth:`fit`, also returning each demonstration's weights.

        Returns:
            The learned ProMP and the (n_demos, n_dofs * n_basis) weights it is the Gaussian of
            (what :mod:`primitives.contextual` pairs with the demonstrations' contexts).
        """
        weights, n_dofs, basis_width, durations = _demonstration_weights(
            trajectories,
            durations_s,
            n_basis=n_basis,
            ridge=ridge,
            width_factor=width_factor,
            cov_reg=cov_reg,
        )
        mean, cov = weight_gaussian(weights, cov_reg)
        promp = cls(mean, cov, n_dofs, n_basis, basis_width, float(durations.mean()))
        return promp, weights

    def basis(self, phases: ArrayLike) -> NDArray[np.float64]:
        """Normalised basis values.

        Args:
            phases: (n_phases,) phases.

        Returns:
            (n_phases, n_basis) basis values; each row sums to one.
        """
        return rbf_basis(phases, self.n_basis, self.basis_width)

    def _basis(self, phases: ArrayLike, derivative: bool) -> NDArray[np.float64]:
        if derivative:
            return rbf_basis_derivative(phases, self.n_basis, self.basis_width) / self.duration_s
        return rbf_basis(phases, self.n_basis, self.basis_width)

    def _mean(self, phi: NDArray[np.float64]) -> NDArray[np.float64]:
        return phi @ self.weight_mean.reshape(self.n_dofs, self.n_basis).T

    def _cov(self, phi: NDArray[np.float64]) -> NDArray[np.float64]:
        blocks = self.weight_cov.reshape(self.n_dofs, self.n_basis, self.n_dofs, self.n_basis)
        return np.einsum("ti,diej,tj->tde", phi, blocks, phi)

    def mean_position(self, phases: ArrayLike) -> NDArray[np.float64]:
        """Mean positions.

        Args:
            phases: (n_phases,) phases.

        Returns:
            (n_phases, n_dofs) mean positions.
        """
        return self._mean(self._basis(phases, derivative=False))

    def covariance_position(self, phases: ArrayLike) -> NDArray[np.float64]:
        """Position covariance across DoFs at each phase (marginal in time).

        Args:
            phases: (n_phases,) phases.

        Returns:
            (n_phases, n_dofs, n_dofs) covariances.
        """
        return self._cov(self._basis(phases, derivative=False))

    def mean_velocity(self, phases: ArrayLike) -> NDArray[np.float64]:
        """Mean velocities per second (phase derivative divided by ``duration_s``).

        Args:
            phases: (n_phases,) phases.

        Returns:
            (n_phases, n_dofs) mean velocities.
        """
        return self._mean(self._basis(phases, derivative=True))

    def covariance_velocity(self, phases: ArrayLike) -> NDArray[np.float64]:
        """Velocity covariance across DoFs at each phase.

        Args:
            phases: (n_phases,) phases.

        Returns:
            (n_phases, n_dofs, n_dofs) covariances.
        """
        return self._cov(self._basis(phases, derivative=True))

    def trajectory(self, n_steps: int) -> NDArray[np.float64]:
        """Mean positions at ``n_steps`` phases evenly spaced over [0, 1].

        Args:
            n_steps: number of samples, >= 2 (sample k is at time k * duration_s / (n_steps - 1)).

        Returns:
            (n_steps, n_dofs) mean positions.
        """
        if n_steps < 2:
            raise PrimitiveError(f"trajectory needs n_steps >= 2, got {n_steps}")
        return self.mean_position(np.linspace(0.0, 1.0, n_steps))

    def sample(
        self, rng: np.random.Generator, phases: ArrayLike, n_samples: int | None = None
    ) -> NDArray[np.float64]:
        """Sample whole trajectories (one weight vector each) at the given phases.

        Args:
            rng: the source of randomness.
            phases: (n_phases,) phases.
            n_samples: number of trajectories; None for a single one.

        Returns:
            (n_phases, n_dofs) if ``n_samples`` is None, else (n_samples, n_phases, n_dofs).
        """
        if n_samples is not None and n_samples < 0:
            raise PrimitiveError(f"sample: n_samples must be >= 0 or None, got {n_samples}")
        phi = self.basis(phases)
        count = 1 if n_samples is None else n_samples
        weights = rng.multivariate_normal(
            self.weight_mean, self.weight_cov, size=count, method="eigh"
        ).reshape(count, self.n_dofs, self.n_basis)
        positions = np.einsum("ti,sdi->std", phi, weights)
        return positions[0] if n_samples is None else positions

    def condition(self, phase: float, position: ArrayLike, position_cov: ArrayLike) -> ProMP:
        """Condition the weights on a via-point (Gaussian conditioning).

        With ``Psi`` the (n_dofs, n_dofs * n_basis) basis matrix at ``phase``:
        ``K = S Psi^T (position_cov + Psi S Psi^T)^-1``, ``mean' = mean + K (position - Psi mean)``,
        ``S' = S - K Psi S``.

        Args:
            phase: the via-point's phase.
            position: (n_dofs,) observed position.
            position_cov: observation covariance: a scalar (times identity), (n_dofs,) variances
                or (n_dofs, n_dofs).

        Returns:
            A new ProMP with the conditioned weight distribution (same duration and basis).

        Raises:
            PrimitiveError: a phase outside [0, 1], a position of the wrong size, a covariance
                that is not symmetric positive semi-definite, or no variance left to condition.
        """
        target = np.asarray(position, dtype=float).reshape(-1)
        if target.shape != (self.n_dofs,):
            raise PrimitiveError(
                f"condition: position must have {self.n_dofs} entries, got shape {target.shape}"
            )
        if not 0.0 <= phase <= 1.0:  # also rejects NaN
            raise PrimitiveError(f"condition: phase must be in [0, 1], got {phase}")
        observation_cov = as_cov(position_cov, self.n_dofs, "condition")
        phi = self.basis([phase])[0]
        size = self.weight_mean.size
        # cross = S Psi^T, (n_dofs * n_basis, n_dofs), without building the block matrix Psi.
        cross = self.weight_cov.reshape(size, self.n_dofs, self.n_basis) @ phi
        innovation_cov = cross.T.reshape(self.n_dofs, self.n_dofs, self.n_basis) @ phi
        innovation_cov = innovation_cov + observation_cov
        if not is_positive_definite(innovation_cov):
            raise PrimitiveError(
                f"condition at phase {phase}: the ProMP has (almost) no variance there to move "
                "(already conditioned, or fitted with cov_reg = 0); pass position_cov > 0"
            )
        gain = np.linalg.solve(innovation_cov, cross.T).T
        predicted = self.weight_mean.reshape(self.n_dofs, self.n_basis) @ phi
        mean = self.weight_mean + gain @ (target - predicted)
        cov = self.weight_cov - gain @ cross.T
        cov = 0.5 * (cov + cov.T)
        return ProMP(mean, cov, self.n_dofs, self.n_basis, self.basis_width, self.duration_s)

    def condition_on_start(self, qpos: ArrayLike, cov: ArrayLike = 0.0) -> ProMP:
        """Condition on the current state at phase 0, so the movement starts where the robot is.

        With the default ``cov = 0`` the start is met exactly, even in directions in which the
        demonstrations did not vary (there only ``cov_reg`` lets the weights move; a small
        positive ``cov`` of the order of ``cov_reg`` would leave a visible fraction of the
        offset unmet).

        Args:
            qpos: (n_dofs,) current positions.
            cov: observation covariance (scalar, (n_dofs,) or (n_dofs, n_dofs)).

        Returns:
            The conditioned ProMP.
        """
        return self.condition(0.0, qpos, cov)

    def to_record(self) -> tuple[dict[str, Any], dict[str, NDArray[np.float64]]]:
        """JSON-able metadata and arrays that :meth:`from_record` restores exactly."""
        meta = {
            "n_dofs": self.n_dofs,
            "n_basis": self.n_basis,
            "basis_width": self.basis_width,
            "duration_s": self.duration_s,
        }
        return meta, {"weight_mean": self.weight_mean, "weight_cov": self.weight_cov}

    @classmethod
    def from_record(
        cls, meta: dict[str, Any], arrays: dict[str, NDArray[np.float64]], source: str
    ) -> ProMP:
        """Rebuild a ProMP from :meth:`to_record` output.

        Args:
            meta: the metadata dict.
            arrays: ``weight_mean`` and ``weight_cov``.
            source: the file or primitive name used in error messages.

        Raises:
            PrimitiveError: naming ``source`` if entries are missing or inconsistent.
        """
        try:
            return cls(
                arrays["weight_mean"],
                arrays["weight_cov"],
                int(meta["n_dofs"]),
                int(meta["n_basis"]),
                float(meta["basis_width"]),
                float(meta["duration_s"]),
            )
        except KeyError as error:
            raise PrimitiveError(f"{source}: ProMP entry {error} is missing") from error
        except PrimitiveError as error:
            raise PrimitiveError(f"{source}: {error}") from error

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save as an npz file with a JSON header (``format``, ``version``); no pickle.

        Args:
            path: the file to write (exactly this name; no suffix is added).
        """
        meta, arrays = self.to_record()
        write_npz(path, {"format": FILE_FORMAT, "version": FILE_VERSION, **meta}, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ProMP:
        """Load a file written by :meth:`save`.

        Raises:
            PrimitiveError: naming ``path`` if it is missing, truncated or of another version.
        """
        header, arrays = read_npz(path, FILE_FORMAT, (FILE_VERSION,))
        return cls.from_record(header, arrays, str(path))


def _demonstration_weights(
    trajectories: Sequence[ArrayLike],
    durations_s: Sequence[float],
    *,
    n_basis: int,
    ridge: float,
    width_factor: float,
    cov_reg: float = 0.0,
) -> tuple[NDArray[np.float64], int, float, NDArray[np.float64]]:
    """Each demonstration's ridge-regularised basis weights (the first half of :meth:`ProMP.fit`).

    Args:
        trajectories: demonstrations, each (n_steps_i, n_dofs); a 1-D array is one DoF.
        durations_s: (n_demos,) each demonstration's duration.
        n_basis: basis functions per DoF.
        ridge: ridge regulariser of the per-demonstration weights (see :meth:`ProMP.fit`).
        width_factor: RBF standard deviation in units of the centre spacing.
        cov_reg: the weight-covariance regulariser the caller adds afterwards; checked here
            (>= 0) with the other options, so that one message names them all.

    Returns:
        (n_demos, n_dofs * n_basis) weights, DoF-major; ``n_dofs``; ``basis_width``;
        (n_demos,) durations.

    Raises:
        PrimitiveError: on empty input, mismatched DoFs or non-finite values.
    """
    if len(trajectories) == 0:
        raise PrimitiveError("ProMP.fit needs at least one demonstration")
    if len(durations_s) != len(trajectories):
        raise PrimitiveError(
            f"ProMP.fit: {len(trajectories)} trajectories but {len(durations_s)} durations"
        )
    if n_basis < 1 or ridge < 0 or cov_reg < 0 or width_factor <= 0:
        raise PrimitiveError(
            f"ProMP.fit: need n_basis >= 1, ridge >= 0, cov_reg >= 0, width_factor > 0; got "
            f"{n_basis}, {ridge}, {cov_reg}, {width_factor}"
        )
    basis_width = width_factor / max(n_basis - 1, 1)
    weights = []
    n_dofs: int | None = None
    for index, raw in enumerate(trajectories):
        demo = np.asarray(raw, dtype=float)
        if demo.ndim == 1:
            demo = demo[:, None]
        if demo.ndim != 2 or demo.shape[0] < 2:
            raise PrimitiveError(
                f"ProMP.fit: trajectory {index} must be (n_steps >= 2, n_dofs), got {demo.shape}"
            )
        if n_dofs is None:
            n_dofs = demo.shape[1]
        elif demo.shape[1] != n_dofs:
            raise PrimitiveError(
                f"ProMP.fit: trajectory {index} has {demo.shape[1]} DoFs, expected {n_dofs}"
            )
        if not np.all(np.isfinite(demo)):
            raise PrimitiveError(f"ProMP.fit: trajectory {index} has non-finite values")
        n_steps = demo.shape[0]
        phi = rbf_basis(np.linspace(0.0, 1.0, n_steps), n_basis, basis_width)
        gram = phi.T @ phi / n_steps + ridge * np.eye(n_basis)
        level = demo.mean(axis=0)
        # (n_basis, n_dofs); shrinks toward the demo's mean level, see the docstring.
        if ridge == 0 and n_steps < n_basis:
            raise PrimitiveError(
                f"ProMP.fit: trajectory {index} has {n_steps} samples for {n_basis} basis "
                "functions; use ridge > 0 or fewer basis functions"
            )
        solved = np.linalg.solve(gram, phi.T @ (demo - level) / n_steps) + level
        weights.append(solved.T.reshape(-1))
    assert n_dofs is not None
    durations = np.asarray(durations_s, dtype=float)
    if not np.all(durations > 0):
        raise PrimitiveError(f"ProMP.fit: durations must be positive, got {durations}")
    return np.stack(weights), n_dofs, basis_width, durations


def weight_gaussian(
    weights: NDArray[np.float64], cov_reg: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean and sample covariance (``ddof=1``; zero for one demonstration) plus ``cov_reg * I``.

    Args:
        weights: (n_demos, n_weights) per-demonstration weights.
        cov_reg: added to the diagonal.

    Returns:
        (n_weights,) mean and (n_weights, n_weights) covariance.
    """
    mean = weights.mean(axis=0)
    if len(weights) > 1:
        cov = np.atleast_2d(np.cov(weights, rowvar=False, ddof=1))
    else:
        cov = np.zeros((mean.size, mean.size))
    return mean, cov + cov_reg * np.eye(mean.size)
