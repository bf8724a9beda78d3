"""The primitive library: named primitives (grammar terminals) with start and end states.

Each primitive carries, besides its ProMP, Gaussian distributions of the full robot state
``[q1..q7, gripper]`` (see :mod:`primitives.hand`) at its start and at its end, estimated from
the demonstration segments. They give the terminal relation of the grammar induction's merge
restriction (paper Section IV-B: a primitive should finish close to where the next one begins).

``can_follow(a, b)`` is a two-sample test of "the end state of ``a`` equals the start state of
``b``": with ``delta = end_mean(a) - start_mean(b)`` and
``S = end_cov(a) + start_cov(b) + diag(state_std_floor ** 2)``, the squared Mahalanobis distance
``delta^T S^-1 delta`` is chi-square with 8 degrees of freedom if the two are the same state, so
``a`` can be followed by ``b`` iff it is at most ``chi2.ppf(follow_prob, 8)`` (26.12 for the
default ``follow_prob = 0.999``). The floor (default 0.02 rad per arm joint, 0.005 m for the
gripper) keeps near-singular covariances, e.g. of a home pose reached exactly every time, from
turning sub-millimetre offsets into "far apart".
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from primitives._npzio import read_npz, write_npz
from primitives.errors import PrimitiveError
from primitives.hand import ARM_DOFS, STATE_DIM, PrimitiveKind, primitive_kind, state_slice
from primitives.promp import ProMP, frozen_array

FILE_FORMAT = "mpgrammar.primitive_library"
FILE_VERSION = 1
DEFAULT_STATE_STD_FLOOR = np.array([0.02] * ARM_DOFS + [0.005])


@dataclass(frozen=True, slots=True, eq=False)
class Segment:
    """One demonstrated execution of a primitive, cut from a recorded task demonstration.

    Args:
        qpos: (n_steps, 7) arm joint positions (rad), sampled uniformly in time.
        gripper: (n_steps,) or (n_steps, 1) gripper opening (m); stored as (n_steps,).
        duration_s: time from the first to the last sample, > 0.
    """

    qpos: NDArray[np.float64]
    gripper: NDArray[np.float64]
    duration_s: float

    def __post_init__(self) -> None:
        qpos = frozen_array(self.qpos)
        gripper = frozen_array(self.gripper)
        if gripper.ndim == 2 and gripper.shape[1] == 1:
            gripper = gripper[:, 0]
        if qpos.ndim != 2 or qpos.shape[1] != ARM_DOFS or qpos.shape[0] < 2:
            raise PrimitiveError(
                f"segment qpos must be (n_steps >= 2, {ARM_DOFS}), got {qpos.shape}"
            )
        if gripper.shape != (qpos.shape[0],):
            raise PrimitiveError(
                f"segment gripper must be ({qpos.shape[0]},) like qpos, got {gripper.shape}"
            )
        if not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(gripper))):
            raise PrimitiveError("segment has non-finite values")
        if not self.duration_s > 0:
            raise PrimitiveError(f"segment duration_s must be positive, got {self.duration_s}")
        object.__setattr__(self, "qpos", qpos)
        object.__setattr__(self, "gripper", gripper)

    def state(self, step: int) -> NDArray[np.float64]:
        """The (8,) robot state ``[qpos[step], gripper[step]]``."""
        return np.append(self.qpos[step], self.gripper[step])

    @property
    def start_state(self) -> NDArray[np.float64]:
        """The (8,) robot state at the first sample."""
        return self.state(0)

    @property
    def end_state(self) -> NDArray[np.float64]:
        """The (8,) robot state at the last sample."""
        return self.state(-1)


def _check_state(name: str, what: str, mean: NDArray[np.float64], cov: NDArray[np.float64]) -> None:
    if mean.shape != (STATE_DIM,) or cov.shape != (STATE_DIM, STATE_DIM):
        raise PrimitiveError(
            f"primitive {name!r}: {what} needs mean ({STATE_DIM},) and cov ({STATE_DIM}, "
            f"{STATE_DIM}), got {mean.shape} and {cov.shape}"
        )


@dataclass(frozen=True, slots=True, eq=False)
class Primitive:
    """A named movement primitive: a grammar terminal.

    Args:
        name: the terminal's name, e.g. ``pick_near`` or ``close``.
        kind: ``"arm"`` (ProMP over the 7 arm joints) or ``"hand"`` (over the gripper opening).
        promp: the ProMP over the DoFs ``dofs`` of the robot state.
        start_mean: (8,) mean robot state at the start.
        start_cov: (8, 8) covariance of the start state.
        end_mean: (8,) mean robot state at the end.
        end_cov: (8, 8) covariance of the end state.
    """

    name: str
    kind: PrimitiveKind
    promp: ProMP
    start_mean: NDArray[np.float64]
    start_cov: NDArray[np.float64]
    end_mean: NDArray[np.float64]
    end_cov: NDArray[np.float64]

    def __post_init__(self) -> None:
        if not self.name or any(ch.isspace() for ch in self.name):
            raise PrimitiveError(f"primitive name {self.name!r} must be non-empty without spaces")
        if self.kind not in ("arm", "hand"):
            raise PrimitiveError(f"primitive {self.name!r}: kind {self.kind!r} is not arm or hand")
        expected = self.dofs.stop - self.dofs.start
        if self.promp.n_dofs != expected:
            raise PrimitiveError(
                f"primitive {self.name!r}: a {self.kind} ProMP needs {expected} DoFs, "
                f"got {self.promp.n_dofs}"
            )
        for attribute in ("start_mean", "start_cov", "end_mean", "end_cov"):
            object.__setattr__(self, attribute, frozen_array(getattr(self, attribute)))
        _check_state(self.name, "start state", self.start_mean, self.start_cov)
        _check_state(self.name, "end state", self.end_mean, self.end_cov)

    @property
    def dofs(self) -> slice:
        """The 8-D robot state DoFs the ProMP moves: ``slice(0, 7)`` or ``slice(7, 8)``."""
        return state_slice(self.kind)


def _gaussian(
    states: NDArray[np.float64], reg: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    mean = states.mean(axis=0)
    if states.shape[0] > 1:
        cov = np.cov(states, rowvar=False, ddof=1)
    else:
        cov = np.zeros((states.shape[1], states.shape[1]))
    return mean, cov + reg * np.eye(states.shape[1])


@dataclass(frozen=True, slots=True, eq=False)
class PrimitiveLibrary:
    """Named primitives with the follow relation used by the grammar induction.

    Args:
        primitives: the primitives, names unique.
        follow_prob: the chi-square quantile of the ``can_follow`` test.
        state_std_floor: (8,) standard deviations added (squared) to the summed covariances.
    """

    primitives: tuple[Primitive, ...]
    follow_prob: float = 0.999
    state_std_floor: NDArray[np.float64] = field(
        default_factory=lambda: DEFAULT_STATE_STD_FLOOR.copy()
    )
    _by_name: dict[str, Primitive] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "primitives", tuple(self.primitives))
        by_name: dict[str, Primitive] = {}
        for primitive in self.primitives:
            if primitive.name in by_name:
                raise PrimitiveError(f"primitive {primitive.name!r} appears twice in the library")
            by_name[primitive.name] = primitive
        object.__setattr__(self, "_by_name", by_name)
        floor = frozen_array(self.state_std_floor)
        if floor.shape != (STATE_DIM,) or not np.all(floor >= 0):
            raise PrimitiveError(f"state_std_floor must be ({STATE_DIM},) and >= 0, got {floor}")
        object.__setattr__(self, "state_std_floor", floor)
        if not 0.0 < self.follow_prob < 1.0:
            raise PrimitiveError(f"follow_prob must be in (0, 1), got {self.follow_prob}")

    @classmethod
    def fit(
        cls,
        segments: Mapping[str, Sequence[Segment]],
        *,
        kinds: Mapping[str, PrimitiveKind] | None = None,
        n_basis: int = 20,
        ridge: float = 1e-8,
        cov_reg: float = 1e-8,
        width_factor: float = 1.0,
        state_cov_reg: float = 1e-8,
        follow_prob: float = 0.999,
        state_std_floor: ArrayLike | None = None,
    ) -> PrimitiveLibrary:
        """Learn every primitive's ProMP and start/end state Gaussians from labelled segments.

        Args:
            segments: for each primitive name, its demonstrated segments (at least one).
            kinds: the kind of each name; default :func:`primitives.hand.primitive_kind`.
            n_basis: basis functions per DoF (see :meth:`ProMP.fit`).
            ridge: ridge regulariser of the per-demonstration weights.
            cov_reg: added to the diagonal of the weight covariances.
            width_factor: RBF width in units of the centre spacing.
            state_cov_reg: added to the diagonal of the start/end state covariances.
            follow_prob: chi-square quantile of ``can_follow``.
            state_std_floor: (8,) floor standard deviations; default 0.02 rad / 0.005 m.

        Returns:
            The library, primitives in the order of ``segments``.

        Raises:
            PrimitiveError: naming the primitive whose segments are empty or malformed.
        """
        primitives = []
        for name, demos in segments.items():
            if len(demos) == 0:
                raise PrimitiveError(f"primitive {name!r}: no segments")
            kind = kinds[name] if kinds is not None and name in kinds else primitive_kind(name)
            dofs = state_slice(kind)
            try:
                trajectories = [np.column_stack([s.qpos, s.gripper])[:, dofs] for s in demos]
                promp = ProMP.fit(
                    trajectories,
                    [s.duration_s for s in demos],
                    n_basis=n_basis,
                    ridge=ridge,
                    cov_reg=cov_reg,
                    width_factor=width_factor,
                )
            except (PrimitiveError, AttributeError) as error:
                raise PrimitiveError(f"primitive {name!r}: {error}") from error
            start_mean, start_cov = _gaussian(
                np.stack([s.start_state for s in demos]), state_cov_reg
            )
            end_mean, end_cov = _gaussian(np.stack([s.end_state for s in demos]), state_cov_reg)
            primitives.append(
                Primitive(name, kind, promp, start_mean, start_cov, end_mean, end_cov)
            )
        floor = DEFAULT_STATE_STD_FLOOR if state_std_floor is None else state_std_floor
        return cls(tuple(primitives), follow_prob, np.asarray(floor, dtype=float))

    @property
    def names(self) -> tuple[str, ...]:
        """The primitive names in library order."""
        return tuple(p.name for p in self.primitives)

    def __getitem__(self, name: str) -> Primitive:
        try:
            return self._by_name[name]
        except KeyError:
            raise PrimitiveError(
                f"unknown primitive {name!r} (library has {', '.join(self.names)})"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __iter__(self) -> Iterator[Primitive]:
        return iter(self.primitives)

    def __len__(self) -> int:
        return len(self.primitives)

    @property
    def follow_threshold(self) -> float:
        """The largest squared Mahalanobis distance for which ``can_follow`` holds."""
        return float(chi2.ppf(self.follow_prob, df=STATE_DIM))

    def follow_distance(self, first: str, second: str) -> float:
        """Squared Mahalanobis distance between ``first``'s end and ``second``'s start state.

        Args:
            first: the preceding primitive.
            second: the following primitive.

        Returns:
            ``delta^T (end_cov + start_cov + diag(floor^2))^-1 delta`` (module docstring).
        """
        before, after = self[first], self[second]
        delta = before.end_mean - after.start_mean
        cov = before.end_cov + after.start_cov + np.diag(self.state_std_floor**2)
        return float(delta @ np.linalg.solve(cov, delta))

    def can_follow(self, first: str, second: str) -> bool:
        """Whether ``second`` may follow ``first``: the end and start states overlap.

        Args:
            first: the preceding primitive.
            second: the following primitive.

        Returns:
            ``follow_distance(first, second) <= follow_threshold``.
        """
        return self.follow_distance(first, second) <= self.follow_threshold

    def follow_relation(self) -> frozenset[tuple[str, str]]:
        """All ordered pairs ``(first, second)``, including ``first == second``, that can follow."""
        return frozenset((a, b) for a in self.names for b in self.names if self.can_follow(a, b))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save as one npz file with a JSON header (format name, version, metadata); no pickle.

        Args:
            path: the file to write (exactly this name; no suffix is added).
        """
        entries: list[dict[str, Any]] = []
        arrays: dict[str, NDArray[np.float64]] = {"state_std_floor": self.state_std_floor}
        for index, primitive in enumerate(self.primitives):
            meta, promp_arrays = primitive.promp.to_record()
            entries.append({"name": primitive.name, "kind": primitive.kind, "promp": meta})
            for key, value in promp_arrays.items():
                arrays[f"{index}/{key}"] = value
            for key in ("start_mean", "start_cov", "end_mean", "end_cov"):
                arrays[f"{index}/{key}"] = getattr(primitive, key)
        header = {
            "format": FILE_FORMAT,
            "version": FILE_VERSION,
            "follow_prob": self.follow_prob,
            "primitives": entries,
        }
        write_npz(path, header, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> PrimitiveLibrary:
        """Load a file written by :meth:`save`.

        Raises:
            PrimitiveError: naming ``path`` if it is missing, truncated, not a library, of another
                version, or inconsistent.
        """
        header, arrays = read_npz(path, FILE_FORMAT, FILE_VERSION)
        source = str(path)
        try:
            primitives = []
            for index, entry in enumerate(header["primitives"]):
                name = entry["name"]
                where = f"{source}: primitive {name!r}"
                prefix = f"{index}/"
                own = {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
                promp = ProMP.from_record(entry["promp"], own, where)
                primitives.append(
                    Primitive(
                        name,
                        entry["kind"],
                        promp,
                        own["start_mean"],
                        own["start_cov"],
                        own["end_mean"],
                        own["end_cov"],
                    )
                )
            return cls(tuple(primitives), float(header["follow_prob"]), arrays["state_std_floor"])
        except (KeyError, TypeError) as error:
            raise PrimitiveError(
                f"{source}: library entry {error} is missing or malformed"
            ) from error
        except PrimitiveError as error:
            if source in str(error):
                raise
            raise PrimitiveError(f"{source}: {error}") from error
