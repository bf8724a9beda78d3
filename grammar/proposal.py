"""The proposal distribution of the Metropolis-Hastings search (paper eqs. 10-14), exactly.

One proposal: pick an operator of the table (:mod:`grammar.operators`) with the mixture of
eq. (10), ``p(op|G) = eta_op [|Omega_op| > 0] / sum``, then let the operator draw a move from
its domain (the paper's four: an element uniformly, eqs. 12-14; split then also its variants,
see :mod:`grammar.operators.split`). A move that gives an invalid grammar is a rejection (the
chain stays), and so is a move the operator could not complete (a split whose condition is
impossible).

The probability reported for a proposed grammar ``G'`` is ``p(op|G)`` times the operator's
*total* probability of producing any grammar equal to ``G'`` up to renaming
(``Structure.key``), summed over all of its choices. Moves to invalid grammars are rejections,
so their probability never enters a Hastings ratio. The reverse probability is that of the
operator's reverse (merge <-> split, chunk <-> insert) from ``G'`` back to ``G``; it is 0 (the
move is always rejected) when that operator cannot produce ``G``, e.g. an insert under which two
productions collapsed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from grammar.errors import GrammarError
from grammar.operators import PAPER_OPERATORS, Operator, OperatorSettings
from grammar.operators.base import Domains
from grammar.operators.continuity import CanFollow
from grammar.structure import Structure, structure_problem

DEFAULT_DUPLICATE_PROBABILITY = 0.25
_CACHE_LIMIT = 20_000


@dataclass(frozen=True, slots=True)
class Proposal:
    """One proposed move.

    Attributes:
        operator: the name of the operator applied.
        structure: the proposed structure (possibly invalid).
        problem: why it is invalid, or None.
        log_forward: log q(G', op | G), the total probability of proposing it (-inf if invalid).
        log_reverse: log q(G, reverse(op) | G') (-inf if invalid or impossible).
        description: what was done, e.g. ``merge(N1, N2)``.
    """

    operator: str
    structure: Structure
    problem: str | None
    log_forward: float
    log_reverse: float
    description: str


def parse_operator_weights(
    text: str, operators: Sequence[Operator] = PAPER_OPERATORS
) -> dict[str, float]:
    """``"merge=1,split=1,chunk=2,insert=2"`` as a dict (missing operators get weight 1).

    Args:
        text: comma-separated ``name=weight`` items.
        operators: the table whose operators may be named.

    Raises:
        GrammarError: an unknown operator or a weight that is not a non-negative number.
    """
    names = tuple(operator.name for operator in operators)
    weights = dict.fromkeys(names, 1.0)
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, _, value = item.partition("=")
        name = name.strip()
        if name not in weights:
            raise GrammarError(f"--op-weights: unknown operator {name!r} (one of {names})")
        try:
            weight = float(value)
        except ValueError:
            raise GrammarError(
                f"--op-weights: weight of {name} is not a number: {value!r}"
            ) from None
        if not math.isfinite(weight) or weight < 0:
            raise GrammarError(f"--op-weights: weight of {name} must be >= 0, got {weight}")
        weights[name] = weight
    return weights


class ProposalDistribution:
    """The mixture proposal q(G', op | G) of eq. (10) with exact total probabilities.

    Args:
        operator_weights: eta_op for each operator (missing ones get 1; 0 disables one).
        can_follow: the continuity relation restricting merge (None: every merge allowed).
        duplicate_probability: the probability that a split keeps two variants of a production.
        min_occurrences: the ``reversible`` domains chunk only sequences that occur at least
            this often (or whole productions of rules with several; see
            :mod:`grammar.operators.chunk`).
        domains: ``"reversible"`` (default) or ``"paper"`` (see :mod:`grammar.operators`).
        distinct: the validity rule "no two nonterminals derive alike" (not in the paper).
        operators: the operator table (default: the paper's four), in mixture order.

    The domains and operator probabilities of a structure are cached by this proposal, keyed by
    the structure with its names (every other input is fixed for the proposal's life); the
    probabilities of moves by the operator and the canonical keys of source and target.

    Raises:
        GrammarError: an unknown operator, a negative or infinite weight, all weights 0, a
            duplicate probability outside [0, 1), unknown domains, min_occurrences < 1, or a
            table with a repeated name or an operator whose reverse is not in it.
    """

    def __init__(
        self,
        operator_weights: Mapping[str, float] | None = None,
        can_follow: CanFollow | None = None,
        duplicate_probability: float = DEFAULT_DUPLICATE_PROBABILITY,
        min_occurrences: int = 1,
        domains: str = "reversible",
        distinct: bool = True,
        operators: Sequence[Operator] = PAPER_OPERATORS,
    ) -> None:
        self._operators = tuple(operators)
        self._by_name = {operator.name: operator for operator in self._operators}
        names = tuple(self._by_name)
        if len(names) != len(self._operators):
            raise GrammarError(f"operator table names an operator twice: {names}")
        for operator in self._operators:
            if operator.reverse not in self._by_name:
                raise GrammarError(
                    f"operator {operator.name}: its reverse {operator.reverse!r} is not in the "
                    f"table {names}"
                )
        weights = dict.fromkeys(names, 1.0)
        for name, weight in (operator_weights or {}).items():
            if name not in weights:
                raise GrammarError(f"unknown operator {name!r} (one of {names})")
            weights[name] = float(weight)
            if not 0.0 <= weights[name] < math.inf:
                raise GrammarError(f"operator weight of {name} must be >= 0, got {weight}")
        if not any(weights.values()):
            raise GrammarError("every operator weight is 0: nothing could ever be proposed")
        self._operator_weights = weights
        self._settings = OperatorSettings(
            domains, can_follow, min_occurrences, duplicate_probability, distinct
        )
        self._probabilities: dict[tuple[str, Any, Any], float] = {}
        self._domains: dict[Any, Domains] = {}
        self._mixtures: dict[Any, dict[str, float]] = {}

    # The settings are read-only: the caches depend on them.
    @property
    def operators(self) -> tuple[Operator, ...]:
        """The operator table, in mixture order."""
        return self._operators

    def operator(self, name: str) -> Operator:
        """The operator of the table called ``name``.

        Raises:
            GrammarError: no operator of the table has that name.
        """
        found = self._by_name.get(name)
        if found is None:
            raise GrammarError(f"unknown operator {name!r} (one of {tuple(self._by_name)})")
        return found

    @property
    def operator_weights(self) -> dict[str, float]:
        """eta_op of every operator (a copy)."""
        return dict(self._operator_weights)

    @property
    def settings(self) -> OperatorSettings:
        """What this proposal's operators read besides the structure."""
        return self._settings

    @property
    def can_follow(self) -> CanFollow | None:
        return self._settings.can_follow

    @property
    def min_occurrences(self) -> int:
        return self._settings.min_occurrences

    @property
    def distinct(self) -> bool:
        return self._settings.distinct

    @property
    def duplicate_probability(self) -> float:
        return self._settings.duplicate_probability

    # -- domains and the mixture ----------------------------------------------------------------

    def domains(self, structure: Structure) -> Domains:
        """The domain of every operator of the table on ``structure``, keyed by name."""
        key = structure.named_key
        found = self._domains.get(key)
        if found is None:
            if len(self._domains) > _CACHE_LIMIT:
                self._domains.clear()
            found = self._domains[key] = MappingProxyType(
                {op.name: op.domain(structure, self._settings) for op in self._operators}
            )
        return found

    def operator_probabilities(self, structure: Structure) -> dict[str, float]:
        """Eq. (10): ``p(op | G)`` for every operator."""
        key = structure.named_key
        found = self._mixtures.get(key)
        if found is None:
            domains = self.domains(structure)
            raw = {
                name: weight if domains[name] else 0.0
                for name, weight in self._operator_weights.items()
            }
            total = sum(raw.values())
            if total <= 0:
                found = dict.fromkeys(raw, 0.0)
            else:
                found = {name: weight / total for name, weight in raw.items()}
            if len(self._mixtures) > _CACHE_LIMIT:
                self._mixtures.clear()
            self._mixtures[key] = found
        return dict(found)

    # -- sampling ------------------------------------------------------------------------------

    def sample(self, structure: Structure, rng: np.random.Generator) -> Proposal:
        """Draw one proposal from ``structure``.

        When no operator with a positive weight has a non-empty domain (e.g. the initial grammar
        of the single demonstration ``a b``), the proposal is operator ``"none"``, invalid: a
        rejection, and the chain stays where it is.
        """
        probabilities = self.operator_probabilities(structure)
        weights = np.array([probabilities[op.name] for op in self._operators])
        if weights.sum() <= 0:
            return Proposal(
                "none", structure, "no operator can be applied", -math.inf, -math.inf, "none"
            )
        operator = self._operators[int(rng.choice(len(self._operators), p=weights / weights.sum()))]
        domain = self.domains(structure)[operator.name]
        move = operator.sample(structure, domain, rng, self._settings)
        description = operator.describe(move)
        if move.problem is not None:
            return Proposal(
                operator.name, structure, move.problem, -math.inf, -math.inf, description
            )
        proposed = operator.apply(structure, move)
        problem = structure_problem(proposed, self.distinct)
        if problem is not None:
            return Proposal(operator.name, proposed, problem, -math.inf, -math.inf, description)
        return Proposal(
            operator.name,
            proposed,
            None,
            self.log_probability(operator.name, structure, proposed),
            self.log_probability(operator.reverse, proposed, structure),
            description,
        )

    # -- exact probabilities -------------------------------------------------------------------

    def log_probability(self, operator: str, source: Structure, target: Structure) -> float:
        """log q(target, operator | source): total over every choice that gives ``target``.

        Raises:
            GrammarError: ``operator`` is not in the table.
        """
        cache_key = (operator, source.key, target.key)
        found = self._probabilities.get(cache_key)
        if found is not None:
            return found
        chosen = self.operator(operator)
        mixture = self.operator_probabilities(source)[operator]
        value = -math.inf
        if mixture > 0.0 and structure_problem(target, self.distinct) is None:
            component = chosen.probability(source, target, self._settings, self.domains)
            if component > 0.0:
                value = math.log(mixture) + math.log(component)
        if len(self._probabilities) > _CACHE_LIMIT:
            self._probabilities.clear()
        self._probabilities[cache_key] = value
        return value
