"""Start and end state distributions and the two measures of "b can follow a".

A :class:`StateDistribution` keeps, for the start or the end of a primitive, the demonstrated
robot states ``[q1..q7, gripper]`` (one per segment) and their Gaussian (mean, covariance).

Two measures of whether the end distribution of ``a`` overlaps the start distribution of ``b``,
both squared Mahalanobis distances compared with ``chi2.ppf(follow_prob, 8)`` (26.12 for
``follow_prob = 0.999``), both regularised by ``state_std_floor`` (default 0.02 rad per arm
joint, 0.005 m for the gripper):

- ``"nearest"`` (the default): each distribution is the mixture of one Gaussian
  ``N(state_i, diag(floor^2))`` per demonstrated state (a kernel density estimate); two mixtures
  overlap iff some pair of components does, i.e. iff
  ``min_ij sum((x_i - y_j)^2 / (2 floor^2))`` is below the threshold (with the default floor,
  within ~0.14 rad on one joint, or ~0.036 m of gripper opening). A demonstrated transition
  shares its boundary state, so it always passes, however rare; and the multi-modal starts of
  a primitive that follows several others (``home`` after ``place_left`` or ``place_right``)
  are not blurred into one wide Gaussian covering the states in between.
- ``"gaussian"``: ``delta^T (S_a_end + S_b_start + diag(floor^2))^-1 delta`` with
  ``delta = mean_a_end - mean_b_start``: the chi-square two-sample test that the two states are
  equal. It needs no samples, but a pooled multi-modal Gaussian is wide: on recorded tic-tac-toe
  demonstrations it lets ``close`` follow ``open`` (0.6 rad apart, distance 25 < 26.12).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from primitives._arrays import frozen_array
from primitives.errors import PrimitiveError
from primitives.hand import ARM_DOFS, STATE_DIM

FollowMeasure = Literal["nearest", "gaussian"]
FOLLOW_MEASURES: tuple[FollowMeasure, ...] = ("nearest", "gaussian")
DEFAULT_STATE_STD_FLOOR = np.array([0.02] * ARM_DOFS + [0.005])


@dataclass(frozen=True, slots=True, eq=False)
class StateDistribution:
    """Demonstrated robot states at a primitive's start or end, and their Gaussian.

    Args:
        mean: (8,) mean state.
        cov: (8, 8) covariance.
        samples: (n_demos, 8) the demonstrated states; None when only the Gaussian is known
            (a version-1 library file), which allows only the "gaussian" measure.
    """

    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    samples: NDArray[np.float64] | None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", frozen_array(self.mean))
        object.__setattr__(self, "cov", frozen_array(self.cov))
        if self.mean.shape != (STATE_DIM,) or self.cov.shape != (STATE_DIM, STATE_DIM):
            raise PrimitiveError(
                f"state distribution needs mean ({STATE_DIM},) and cov ({STATE_DIM}, "
                f"{STATE_DIM}), got {self.mean.shape} and {self.cov.shape}"
            )
        if self.samples is None:
            return
        samples = frozen_array(self.samples)
        if samples.ndim != 2 or samples.shape[1] != STATE_DIM or not samples.size:
            raise PrimitiveError(
                f"state distribution needs samples (n >= 1, {STATE_DIM}), got {samples.shape}"
            )
        object.__setattr__(self, "samples", samples)

    @classmethod
    def from_samples(cls, samples: ArrayLike, cov_reg: float = 1e-8) -> StateDistribution:
        """Estimate the Gaussian from demonstrated states.

        Args:
            samples: (n_demos, 8) states.
            cov_reg: added to the diagonal of the sample covariance (zero for one sample).

        Returns:
            The distribution, keeping the samples.
        """
        states = np.atleast_2d(np.asarray(samples, dtype=float))
        if states.shape[0] > 1:
            cov = np.cov(states, rowvar=False, ddof=1)
        else:
            cov = np.zeros((states.shape[1], states.shape[1]))
        return cls(states.mean(axis=0), cov + cov_reg * np.eye(states.shape[1]), states)


def gaussian_follow_distance(
    end: StateDistribution, start: StateDistribution, floor: NDArray[np.float64]
) -> float:
    """Squared Mahalanobis distance of the means under the summed covariances plus the floor.

    Args:
        end: the preceding primitive's end distribution.
        start: the following primitive's start distribution.
        floor: (8,) floor standard deviations.

    Returns:
        ``delta^T (end.cov + start.cov + diag(floor^2))^-1 delta``.
    """
    delta = end.mean - start.mean
    cov = end.cov + start.cov + np.diag(floor**2)
    return float(delta @ np.linalg.solve(cov, delta))


def nearest_follow_distance(
    end: StateDistribution, start: StateDistribution, floor: NDArray[np.float64]
) -> float:
    """Smallest squared Mahalanobis distance between demonstrated end and start states.

    Args:
        end: the preceding primitive's end distribution.
        start: the following primitive's start distribution.
        floor: (8,) kernel standard deviations, all > 0.

    Returns:
        ``min_ij sum((end.samples[i] - start.samples[j])^2 / (2 floor^2))``.

    Raises:
        PrimitiveError: if a distribution has no samples.
    """
    if end.samples is None or start.samples is None:
        raise PrimitiveError(
            "the nearest follow measure needs the demonstrated states (not in a version-1 file)"
        )
    scaled = (end.samples[:, None, :] - start.samples[None, :, :]) / floor
    return float(np.min(np.sum(scaled**2, axis=2)) / 2.0)
