"""The primitive library: named primitives (grammar terminals) with start and end states.

Each primitive carries, besides its ProMP, the distributions of the full robot state
``[q1..q7, gripper]`` (see :mod:`primitives.hand`) at its start and at its end, estimated from
the demonstration segments (:mod:`primitives.continuity`). They give the terminal relation of
the grammar induction's merge restriction (paper Section IV-B: a primitive should finish close to
where the next one begins): ``can_follow(a, b)`` holds iff the follow distance of a's end and b's
start distributions (``follow_measure``, "nearest" by default) is at most
``chi2.ppf(follow_prob, 8)`` (26.12 for the default ``follow_prob = 0.999``).

Contextual primitives: see :mod:`primitives.primitive`; ``can_follow`` compares their
marginal start and end states.

File: one npz (no pickle) with a JSON header naming the format and its version; the arrays of
primitive ``i`` are stored under ``"{i}/..."``. Version 3 adds the optional context of a
primitive (``"context": {"names": [...]}`` in its header entry, arrays ``{i}/context_samples``,
``context_mean``, ``context_cov``, ``context_weight_cross_cov``, ``context_end_cross_cov``); a
library without contextual primitives is still written as version 2, as before.

The header may also hold ``recording``: how the demonstrations behind the library were obtained
(``demonstrations``, ``physics_steps`` spent recording them, including discarded attempts, and
``physics_steps_per_demonstration``); readers that do not know it ignore it, so the version is
unchanged. ``compare`` charges it to every agent that executes the library's primitives.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import chdtri

from mpgrammar.files import read_bytes
from primitives._arrays import frozen_array
from primitives._npzio import read_npz, write_npz
from primitives.continuity import (
    DEFAULT_STATE_STD_FLOOR,
    FOLLOW_MEASURES,
    FollowMeasure,
    StateDistribution,
    gaussian_follow_distance,
    nearest_follow_distance,
)
from primitives.errors import PrimitiveError
from primitives.hand import STATE_DIM, PrimitiveKind, primitive_kind, state_slice
from primitives.primitive import Primitive, PrimitiveContext
from primitives.promp import ProMP
from primitives.segment import Segment

__all__ = ["Primitive", "PrimitiveContext", "PrimitiveLibrary", "Segment", "StateDistribution"]

FILE_FORMAT = "mpgrammar.primitive_library"
# Version 2 added the demonstrated start/end states and the follow measure; version-1 files
# (Gaussians only) are still read, with the "gaussian" measure. Version 3 = version 2 plus
# optional contexts; it is written only for a library that has a contextual primitive.
FILE_VERSION = 3
READABLE_VERSIONS = (1, 2, 3)
_CONTEXT_ARRAYS = ("samples", "mean", "cov", "weight_cross_cov", "end_cross_cov")


@dataclass(frozen=True, slots=True, eq=False)
class PrimitiveLibrary:
    """Named primitives with the follow relation used by the grammar induction.

    Args:
        primitives: the primitives, names unique.
        follow_prob: the chi-square quantile of the ``can_follow`` test.
        state_std_floor: (8,) regularising standard deviations (see ``primitives.continuity``).
        follow_measure: ``"nearest"`` (demonstrated states) or ``"gaussian"`` (means and
            covariances).
        recording: JSON-able facts of the recording the library was learned from (see the
            module docstring); empty when unknown.
    """

    primitives: tuple[Primitive, ...]
    follow_prob: float = 0.999
    state_std_floor: NDArray[np.float64] = field(
        default_factory=lambda: DEFAULT_STATE_STD_FLOOR.copy()
    )
    follow_measure: FollowMeasure = "nearest"
    recording: Mapping[str, Any] = field(default_factory=dict)
    _by_name: dict[str, Primitive] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "primitives", tuple(self.primitives))
        by_name: dict[str, Primitive] = {}
        for primitive in self.primitives:
            if primitive.name in by_name:
                raise PrimitiveError(f"primitive {primitive.name!r} appears twice in the library")
            by_name[primitive.name] = primitive
        object.__setattr__(self, "_by_name", by_name)
        if not isinstance(self.recording, Mapping):
            raise PrimitiveError(f"recording must be a mapping, got {type(self.recording)}")
        object.__setattr__(self, "recording", dict(self.recording))
        floor = frozen_array(self.state_std_floor)
        if self.follow_measure not in FOLLOW_MEASURES:
            raise PrimitiveError(
                f"follow_measure {self.follow_measure!r} is not one of {', '.join(FOLLOW_MEASURES)}"
            )
        smallest = 0.0 if self.follow_measure == "gaussian" else np.nextafter(0.0, 1.0)
        if floor.shape != (STATE_DIM,) or not np.all(floor >= smallest):
            raise PrimitiveError(
                f"state_std_floor must be ({STATE_DIM},) and > 0 (>= 0 for the gaussian "
                f"measure), got {floor}"
            )
        object.__setattr__(self, "state_std_floor", floor)
        if not 0.0 < self.follow_prob < 1.0:
            raise PrimitiveError(f"follow_prob must be in (0, 1), got {self.follow_prob}")
        if self.follow_measure == "nearest":
            for primitive in self.primitives:
                if primitive.start.samples is None or primitive.end.samples is None:
                    raise PrimitiveError(
                        f"primitive {primitive.name!r}: the nearest follow measure needs the "
                        "demonstrated start and end states"
                    )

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
        follow_measure: FollowMeasure = "nearest",
        context_names: Mapping[str, Sequence[str]] | None = None,
        context_reg: float = 1e-8,
    ) -> PrimitiveLibrary:
        """Learn every primitive's ProMP and start/end state distributions from labelled segments.

        A primitive whose segments carry a context (all of them, of one size) becomes contextual
        (see the module docstring).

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
            follow_measure: ``"nearest"`` or ``"gaussian"`` (``primitives.continuity``).
            context_names: for contextual primitives, the names of their context entries;
                default ``context_0``, ``context_1``, ...
            context_reg: added to the diagonal of the context covariances
                (``primitives.contextual``).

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
                promp, weights = ProMP.fit_with_weights(
                    trajectories,
                    [s.duration_s for s in demos],
                    n_basis=n_basis,
                    ridge=ridge,
                    cov_reg=cov_reg,
                    width_factor=width_factor,
                )
                names = None if context_names is None else context_names.get(name)
                context = PrimitiveContext.from_segments(demos, weights, names, context_reg)
            except (PrimitiveError, AttributeError) as error:
                raise PrimitiveError(f"primitive {name!r}: {error}") from error
            start = StateDistribution.from_samples([s.start_state for s in demos], state_cov_reg)
            end = StateDistribution.from_samples([s.end_state for s in demos], state_cov_reg)
            primitives.append(Primitive(name, kind, promp, start, end, context))
        floor = DEFAULT_STATE_STD_FLOOR if state_std_floor is None else state_std_floor
        return cls(tuple(primitives), follow_prob, np.asarray(floor, dtype=float), follow_measure)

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
        """The largest follow distance for which ``can_follow`` holds."""
        return float(chdtri(STATE_DIM, 1.0 - self.follow_prob))  # chi2.ppf(follow_prob, 8)

    def follow_distance(self, first: str, second: str) -> float:
        """Squared Mahalanobis distance between ``first``'s end and ``second``'s start.

        Args:
            first: the preceding primitive.
            second: the following primitive.

        Returns:
            The distance under ``follow_measure`` (see ``primitives.continuity``).
        """
        end, start = self[first].end, self[second].start
        if self.follow_measure == "gaussian":
            return gaussian_follow_distance(end, start, self.state_std_floor)
        return nearest_follow_distance(end, start, self.state_std_floor)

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

    def follow_relation_text(self) -> str:
        """The follow relation as ``mpgrammar induce --follow`` reads it: one ``a b`` line per pair.

        Comment lines (``#``) first name the measure, its threshold and each primitive.

        Returns:
            The text, ending in a newline.
        """
        lines = [
            f"# {len(self)} primitives; b may follow a iff follow_distance(a, b) <= "
            f"{self.follow_threshold:.2f} (measure {self.follow_measure!r}, "
            f"follow_prob {self.follow_prob})"
        ]
        for primitive in self.primitives:
            context = primitive.context
            lines.append(
                f"# {primitive.name}: {primitive.kind}, {primitive.promp.duration_s:.2f} s, "
                f"{primitive.promp.n_basis} basis functions"
                + ("" if context is None else f", context ({', '.join(context.names)})")
            )
        relation = self.follow_relation()
        lines += [f"{a} {b}" for a in self.names for b in self.names if (a, b) in relation]
        return "\n".join(lines) + "\n"

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save as one npz file with a JSON header (format name, version, metadata); no pickle.

        Version 2 when no primitive is contextual, else version 3 (see the module docstring).

        Args:
            path: the file to write (exactly this name; no suffix is added).
        """
        entries: list[dict[str, Any]] = []
        arrays: dict[str, NDArray[np.float64]] = {"state_std_floor": self.state_std_floor}
        for index, primitive in enumerate(self.primitives):
            meta, promp_arrays = primitive.promp.to_record()
            entry: dict[str, Any] = {"name": primitive.name, "kind": primitive.kind, "promp": meta}
            if primitive.context is not None:
                entry["context"] = {"names": list(primitive.context.names)}
                for key in _CONTEXT_ARRAYS:
                    arrays[f"{index}/context_{key}"] = getattr(primitive.context, key)
            entries.append(entry)
            for key, value in promp_arrays.items():
                arrays[f"{index}/{key}"] = value
            for side in ("start", "end"):
                state = getattr(primitive, side)
                arrays[f"{index}/{side}_mean"] = state.mean
                arrays[f"{index}/{side}_cov"] = state.cov
                if state.samples is not None:
                    arrays[f"{index}/{side}_samples"] = state.samples
        contextual = any(primitive.context is not None for primitive in self.primitives)
        header = {
            "format": FILE_FORMAT,
            "version": FILE_VERSION if contextual else 2,
            "follow_prob": self.follow_prob,
            "follow_measure": self.follow_measure,
            "primitives": entries,
        }
        if self.recording:
            header["recording"] = dict(self.recording)
        write_npz(path, header, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> PrimitiveLibrary:
        """Load a file written by :meth:`save`.

        Raises:
            PrimitiveError: naming ``path`` if it is missing, truncated, not a library, of another
                version, or inconsistent.
        """
        header, arrays = read_npz(path, FILE_FORMAT, READABLE_VERSIONS)
        source = str(path)
        try:
            primitives = []
            for index, entry in enumerate(header["primitives"]):
                name = entry["name"]
                where = f"{source}: primitive {name!r}"
                prefix = f"{index}/"
                own = {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
                promp = ProMP.from_record(entry["promp"], own, where)
                states = [
                    StateDistribution(
                        own[f"{side}_mean"], own[f"{side}_cov"], own.get(f"{side}_samples")
                    )
                    for side in ("start", "end")
                ]
                context = None
                if "context" in entry:
                    if header["version"] < 3:
                        raise PrimitiveError(
                            f"{where}: a context in a version-{header['version']} file"
                        )
                    context = PrimitiveContext(
                        tuple(entry["context"]["names"]),
                        *(own[f"context_{key}"] for key in _CONTEXT_ARRAYS),
                    )
                start, end = states
                primitives.append(Primitive(name, entry["kind"], promp, start, end, context))
            measure: FollowMeasure = (
                "gaussian" if header["version"] == 1 else header["follow_measure"]
            )
            recording = header.get("recording", {})
            if not isinstance(recording, dict):
                raise PrimitiveError(f"{source}: the recording entry is not a JSON object")
            return cls(
                tuple(primitives),
                float(header["follow_prob"]),
                arrays["state_std_floor"],
                measure,
                recording,
            )
        except (KeyError, TypeError) as error:
            raise PrimitiveError(
                f"{source}: library entry {error} is missing or malformed"
            ) from error
        except PrimitiveError as error:
            if source in str(error):
                raise
            raise PrimitiveError(f"{source}: {error}") from error
        except ValueError as error:  # a header value of the wrong type, e.g. follow_prob "abc"
            raise PrimitiveError(f"{source}: malformed library entry ({error})") from error


def parse_follow_relation(text: str, source: str = "<follow>") -> frozenset[tuple[str, str]]:
    """The pairs of a follow relation in :meth:`PrimitiveLibrary.follow_relation_text`'s format.

    Args:
        text: one ``a b`` line per pair (b may follow a); ``#`` starts a comment.
        source: the file name for messages.

    Raises:
        PrimitiveError: a line that is not two names.
    """
    pairs = set()
    for number, line in enumerate(text.splitlines(), start=1):
        fields = line.split("#", 1)[0].split()
        if not fields:
            continue
        if len(fields) != 2:
            raise PrimitiveError(f"{source}:{number}: expected 'a b' (b may follow a)")
        pairs.add((fields[0], fields[1]))
    return frozenset(pairs)


def read_follow_relation(path: str | os.PathLike[str]) -> frozenset[tuple[str, str]]:
    """The follow relation file ``path`` (``mpgrammar induce --follow``) as a set of pairs.

    Raises:
        PrimitiveError: the file cannot be read, is not UTF-8 text, or has a bad line.
        LimitError: the file is larger than ``MPGRAMMAR_MAX_FILE_BYTES``.
    """
    data = read_bytes(path, "follow relation", PrimitiveError)
    try:
        text = data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        raise PrimitiveError(
            f"{path}:{line}: cannot read follow relation: not UTF-8 text "
            f"(byte 0x{data[error.start]:02x})"
        ) from None
    return parse_follow_relation(text, str(path))
