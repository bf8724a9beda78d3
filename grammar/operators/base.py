"""What every operator implements (:class:`Operator`), and the values it reads and returns.

The interface is described in :mod:`grammar.operators`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from grammar.errors import GrammarError
from grammar.operators.continuity import CanFollow
from grammar.structure import Structure

DOMAIN_KINDS = ("reversible", "paper")
"""The two variants of the domains (see :mod:`grammar.operators`)."""

Domains = Mapping[str, tuple[Any, ...]]
"""The domain of every operator of a table for one structure, keyed by operator name."""

DomainsOf = Callable[[Structure], Domains]
"""The (cached) domains of any structure: what :meth:`Operator.probability` looks them up in."""


@dataclass(frozen=True, slots=True)
class OperatorSettings:
    """What the operators read besides the structure (fixed for a proposal's life).

    Args:
        domains: ``"reversible"`` or ``"paper"`` (see :mod:`grammar.operators`).
        can_follow: the continuity relation (None: every merge and split allowed).
        min_occurrences: the ``reversible`` chunk's least number of occurrences.
        duplicate_probability: the probability that a split keeps two variants of a production
            (0: the paper's split, one variant each).
        distinct: the validity rule "no two nonterminals derive alike" (see
            :func:`grammar.structure.structure_problem`).

    Raises:
        GrammarError: unknown domains, ``min_occurrences`` < 1 or a duplicate probability
            outside [0, 1).
    """

    domains: str = "reversible"
    can_follow: CanFollow | None = None
    min_occurrences: int = 2
    duplicate_probability: float = 0.25
    distinct: bool = True

    def __post_init__(self) -> None:
        if self.domains not in DOMAIN_KINDS:
            raise GrammarError(
                f"unknown domains {self.domains!r} (one of {', '.join(DOMAIN_KINDS)})"
            )
        if self.min_occurrences < 1:
            raise GrammarError(f"min_occurrences must be >= 1, got {self.min_occurrences}")
        if not 0.0 <= self.duplicate_probability < 1.0:
            raise GrammarError("duplicate_probability must be in [0, 1)")


@dataclass(frozen=True, slots=True)
class Move:
    """One move of an operator with all of its choices made.

    Attributes:
        element: the element of the operator's domain (a pair of names, a sequence, a name).
        choices: the further choices the element leaves open (split: the variants kept of each
            production it involves); ``()`` when there are none.
        problem: why no move could be completed from this element (the proposal is then a
            rejection), or None.
    """

    element: Any
    choices: Any = ()
    problem: str | None = None


class Operator(ABC):
    """One operator of the grammar space and its share of the proposal (eq. 10's component).

    Subclasses set :attr:`name` and :attr:`reverse` and implement :meth:`domain`,
    :meth:`apply` and :meth:`probability`; the defaults of :meth:`moves`, :meth:`sample` and
    :meth:`describe` suit an operator whose domain elements are complete moves, drawn
    uniformly. An operator holds no state: its settings come in as arguments.
    """

    name: ClassVar[str]
    """The operator's name (in traces, operator weights and ``--op-weights``)."""
    reverse: ClassVar[str]
    """The name of the operator that undoes this one's moves (its own name: self-reverse)."""

    @abstractmethod
    def domain(self, structure: Structure, settings: OperatorSettings) -> tuple[Any, ...]:
        """Omega_op: the elements this operator may be applied at, in a fixed order."""

    def moves(
        self, structure: Structure, element: Any, settings: OperatorSettings
    ) -> Iterator[Move]:
        """Every move :meth:`sample` can draw at ``element``, without randomness."""
        yield Move(element)

    @abstractmethod
    def apply(self, structure: Structure, move: Move) -> Structure:
        """The structure after ``move`` (deterministic; may be invalid, never mutates)."""

    def sample(
        self,
        structure: Structure,
        domain: tuple[Any, ...],
        rng: np.random.Generator,
        settings: OperatorSettings,
    ) -> Move:
        """Draw a move from ``structure``, whose (non-empty) domain is ``domain``: by default
        one element uniformly (eqs. 12-14)."""
        return Move(domain[int(rng.integers(len(domain)))])

    @abstractmethod
    def probability(
        self,
        source: Structure,
        target: Structure,
        settings: OperatorSettings,
        domains: DomainsOf,
    ) -> float:
        """q_op(target | source): the total probability with which :meth:`sample` yields a
        structure equal to ``target`` up to renaming (``Structure.key``), given that this
        operator was chosen. ``target`` is valid; ``domains`` gives the domains of any
        structure (``domains(source)[self.name]`` is what :meth:`sample` drew from)."""

    def describe(self, move: Move) -> str:
        """The move as the trace writes it, e.g. ``insert(N1)``."""
        return f"{self.name}({move.element})"
