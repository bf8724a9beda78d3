"""A named movement primitive (a grammar terminal), contextual or not.

Contextual primitives (:mod:`primitives.contextual`): a primitive learned from segments that
carry a context (the pose of the object it acts on) also keeps a :class:`PrimitiveContext`: the
joint statistics of its weights, its end state and the context. Executing it in a context
(``Primitive.promp_given``, ``Primitive.end_given``) conditions both the ProMP and the end state
aimed at on that context. Its ``start`` and ``end`` stay the distributions of the demonstrated
states over all demonstrated contexts, and ``can_follow`` compares those: the grammar's terminals
are context-free, so "b may follow a" means "in some demonstrated context", and with the
"nearest" measure a demonstrated transition passes whatever the contexts were, while the
demonstrated states of a wide context range are not blurred into one Gaussian. Without a context
(``context=None``) a contextual primitive runs its marginal ProMP, which is the ProMP a
non-contextual fit of the same segments gives.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from primitives._arrays import frozen_array
from primitives.contextual import (
    ContextualProMP,
    condition_on_context,
    cross_covariance,
    sample_statistics,
)
from primitives.continuity import StateDistribution
from primitives.errors import PrimitiveError
from primitives.hand import STATE_DIM, PrimitiveKind, state_slice
from primitives.promp import ProMP
from primitives.segment import Segment


@dataclass(frozen=True, slots=True, eq=False)
class PrimitiveContext:
    """What a library keeps of a contextual primitive's context.

    Args:
        names: one name per context entry, e.g. ``("stone_near.x", "stone_near.y")``; names
            say what the scene must supply, in metres or radians.
        samples: (n_demos, n_context) the demonstrated contexts.
        mean: (n_context,) their mean.
        cov: (n_context, n_context) their covariance plus ``context_reg * I``.
        weight_cross_cov: (n_weights, n_context) covariance of the ProMP weights with the context.
        end_cross_cov: (8, n_context) covariance of the demonstrated end states with the context.
    """

    names: tuple[str, ...]
    samples: NDArray[np.float64]
    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    weight_cross_cov: NDArray[np.float64]
    end_cross_cov: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "names", tuple(str(name) for name in self.names))
        for key in ("samples", "mean", "cov", "weight_cross_cov", "end_cross_cov"):
            object.__setattr__(self, key, frozen_array(getattr(self, key)))
        k = len(self.names)
        shapes = (self.samples.shape[1:], self.mean.shape, self.cov.shape)
        if (
            k < 1
            or shapes != ((k,), (k,), (k, k))
            or self.samples.shape[0] < 1
            or self.weight_cross_cov.ndim != 2
            or self.weight_cross_cov.shape[1] != k
            or self.end_cross_cov.shape[1:] != (k,)
        ):
            raise PrimitiveError(
                f"a context of {k} names needs samples (n, {k}), mean ({k},), cov ({k}, {k}) and "
                f"cross-covariances (., {k}); got {self.samples.shape}, {self.mean.shape}, "
                f"{self.cov.shape}, {self.weight_cross_cov.shape}, {self.end_cross_cov.shape}"
            )

    @classmethod
    def fit(
        cls,
        names: Sequence[str],
        contexts: ArrayLike,
        weights: ArrayLike,
        end_states: ArrayLike,
        context_reg: float = 1e-8,
    ) -> PrimitiveContext:
        """The context statistics of paired demonstrations.

        Args:
            names: the context entries' names.
            contexts: (n_demos, n_context) demonstrated contexts.
            weights: (n_demos, n_weights) the demonstrations' ProMP weights.
            end_states: (n_demos, 8) the demonstrations' end states.
            context_reg: added to the diagonal of the context covariance.
        """
        values = np.asarray(contexts, dtype=float)
        mean, cov = sample_statistics(values, context_reg, "context")
        return cls(
            tuple(names),
            values,
            mean,
            cov,
            cross_covariance(weights, values),
            cross_covariance(end_states, values),
        )

    @property
    def size(self) -> int:
        """The context's dimension."""
        return len(self.names)

    @classmethod
    def from_segments(
        cls,
        demos: Sequence[Segment],
        weights: NDArray[np.float64],
        names: Sequence[str] | None,
        context_reg: float,
    ) -> PrimitiveContext | None:
        """The context statistics of a primitive's segments, or None if none carries a context."""
        contexts = [segment.context for segment in demos]
        given = [context for context in contexts if context is not None]
        if not given:
            if names is not None:
                raise PrimitiveError("context names given, but no segment carries a context")
            return None
        if len(given) != len(contexts):
            raise PrimitiveError(
                f"{len(given)} of {len(contexts)} segments carry a context (all or none must)"
            )
        sizes = sorted({context.size for context in given})
        if len(sizes) > 1:
            raise PrimitiveError(f"segment contexts have different sizes {sizes}")
        entry_names = tuple(f"context_{j}" for j in range(sizes[0])) if names is None else names
        if len(entry_names) != sizes[0]:
            raise PrimitiveError(
                f"{len(entry_names)} context names for contexts of {sizes[0]} entries"
            )
        end_states = np.stack([segment.end_state for segment in demos])
        return cls.fit(entry_names, np.stack(given), weights, end_states, context_reg)


@dataclass(frozen=True, slots=True, eq=False)
class Primitive:
    """A named movement primitive: a grammar terminal.

    Args:
        name: the terminal's name, e.g. ``pick_near`` or ``close``.
        kind: ``"arm"`` (ProMP over the 7 arm joints) or ``"hand"`` (over the gripper opening).
        promp: the ProMP over the DoFs ``dofs`` of the robot state.
        start: the robot state distribution at the start.
        end: the robot state distribution at the end.
        context: for a contextual primitive, its context statistics; ``promp``, ``start`` and
            ``end`` are then the marginals over the demonstrated contexts.
    """

    name: str
    kind: PrimitiveKind
    promp: ProMP
    start: StateDistribution
    end: StateDistribution
    context: PrimitiveContext | None = None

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
        context = self.context
        if context is not None and (
            context.weight_cross_cov.shape[0] != self.promp.weight_mean.size
            or context.end_cross_cov.shape[0] != STATE_DIM
        ):
            raise PrimitiveError(
                f"primitive {self.name!r}: its context's cross-covariances must have "
                f"{self.promp.weight_mean.size} and {STATE_DIM} rows, got "
                f"{context.weight_cross_cov.shape} and {context.end_cross_cov.shape}"
            )

    def _context(self) -> PrimitiveContext:
        if self.context is None:
            raise PrimitiveError(f"primitive {self.name!r} takes no context")
        return self.context

    def checked_context(self, context: ArrayLike) -> NDArray[np.float64]:
        """``context`` as a (n_context,) float array.

        Raises:
            PrimitiveError: the primitive takes no context, or ``context`` is not its size.
        """
        expected = self._context()
        values = np.asarray(context, dtype=float).reshape(-1)
        if values.shape != (expected.size,) or not np.all(np.isfinite(values)):
            raise PrimitiveError(
                f"primitive {self.name!r}: its context is {expected.size} finite numbers "
                f"({', '.join(expected.names)}), got {np.asarray(context)!r}"
            )
        return values

    @property
    def contextual_promp(self) -> ContextualProMP:
        """The joint Gaussian of the ProMP's weights and the context.

        Raises:
            PrimitiveError: the primitive is not contextual.
        """
        context = self._context()
        return ContextualProMP(self.promp, context.mean, context.cov, context.weight_cross_cov)

    def promp_given(self, context: ArrayLike | None) -> ProMP:
        """The ProMP to execute in ``context``: conditioned on it, or the marginal for None.

        Args:
            context: (n_context,) the observed context, or None.

        Raises:
            PrimitiveError: a context for a primitive that takes none, or of the wrong size.
        """
        if context is None:
            return self.promp
        return self.contextual_promp.condition_on_context(self.checked_context(context))

    def end_given(self, context: ArrayLike | None) -> StateDistribution:
        """The end state distribution in ``context`` (Gaussian only), or ``end`` for None.

        Args:
            context: (n_context,) the observed context, or None.

        Raises:
            PrimitiveError: a context for a primitive that takes none, or of the wrong size.
        """
        if context is None:
            return self.end
        observed = self.checked_context(context)
        stats = self._context()
        mean, cov = condition_on_context(
            self.end.mean, self.end.cov, stats.end_cross_cov, stats.mean, stats.cov, observed
        )
        return StateDistribution(mean, cov, None)

    @property
    def dofs(self) -> slice:
        """The 8-D robot state DoFs the ProMP moves: ``slice(0, 7)`` or ``slice(7, 8)``."""
        return state_slice(self.kind)
