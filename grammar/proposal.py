"""The proposal distribution of the Metropolis-Hastings search (paper eqs. 10-14), exactly.

One proposal: pick an operator with the mixture of eq. (10), ``p(op|G) = eta_op [|Omega_op| > 0]
/ sum``, then one random element of its domain uniformly, then (split only) the variants:

- **merge**: an unordered pair of the merge domain uniformly (eq. 12).
- **chunk**: a sequence of the chunk domain uniformly (eq. 13).
- **insert**: a nonterminal of the insert domain uniformly (eq. 14).
- **split**: a nonterminal of the split domain (:mod:`grammar.domains`) uniformly; then,
  independently for each production it involves (with ``V`` variants, see
  :mod:`grammar.operators`): with probability ``1 - duplicate`` one variant uniformly
  (probability ``(1 - duplicate) / V`` each), else two distinct variants uniformly
  (``duplicate / C(V, 2)`` each); a production with ``V = 1`` is kept as is. This replaces the
  hypergeometric terms of eq. (11), which describe no concrete sampler: with one variant per
  production it is the paper's split (productions and occurrences assigned to ``A_j``/``A_k``
  independently and uniformly), and two variants undo a merge under which two productions
  collapsed (``START -> D1 | D2`` merged to ``START -> M``), which the paper's split cannot undo.
  The draw is conditioned, by rejection, on both ``A_j`` and ``A_k`` getting a production and
  an occurrence; the reported probability divides by that condition's probability (computed by
  inclusion-exclusion). A split where the condition is impossible is a rejection (the chain
  stays); so is any other choice that gives an invalid grammar.

The probability reported for a proposed grammar ``G'`` is the *total* probability with which this
sampler produces any grammar equal to ``G'`` up to renaming (``Structure.key``), summed over all
choices: for merge the pairs whose merge gives ``G'``; for split every ordered pair
``(A_j, A_k)`` of ``G'`` whose merge gives back ``G`` (each order is its own choice); for chunk
the sequences whose chunk gives ``G'``; for insert the nonterminals whose insertion gives ``G'``.
Moves to invalid grammars are rejections, so their probability never enters a Hastings ratio.
The reverse probability is that of the complementary operator (merge <-> split,
chunk <-> insert) from ``G'`` back to ``G``; it is 0 (the move is always rejected) when that
operator cannot produce ``G``, e.g. an insert under which two productions collapsed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from grammar.domains import DomainRules, Domains
from grammar.errors import GrammarError
from grammar.operators import (
    CanFollow,
    chunk,
    insert,
    involved_productions,
    merge,
    split,
    variant_count,
)
from grammar.split_choice import (
    rule_skeletons,
    skeleton_sets,
    split_condition_probability,
    split_is_usable,
)
from grammar.structure import Rhs, Structure, isomorphism, structure_problem

OPERATORS = ("merge", "split", "chunk", "insert")
REVERSE = {"merge": "split", "split": "merge", "chunk": "insert", "insert": "chunk"}
DEFAULT_DUPLICATE_PROBABILITY = 0.25
_CACHE_LIMIT = 20_000


@dataclass(frozen=True, slots=True)
class Proposal:
    """One proposed move.

    Attributes:
        operator: the operator applied.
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


def parse_operator_weights(text: str) -> dict[str, float]:
    """``"merge=1,split=1,chunk=2,insert=2"`` as a dict (missing operators get weight 1).

    Raises:
        GrammarError: an unknown operator or a weight that is not a non-negative number.
    """
    weights = dict.fromkeys(OPERATORS, 1.0)
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, _, value = item.partition("=")
        name = name.strip()
        if name not in weights:
            raise GrammarError(f"--op-weights: unknown operator {name!r} (one of {OPERATORS})")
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
            this often (or whole productions of rules with several; see :mod:`grammar.domains`).
        domains: ``"reversible"`` (default) or ``"paper"`` (see :mod:`grammar.domains`).
        distinct: the validity rule "no two nonterminals derive alike" (not in the paper).

    The domains and operator probabilities of a structure are cached by this proposal, keyed by
    the structure with its names (every other input is fixed for the proposal's life); the
    probabilities of moves by the canonical keys of source and target.

    Raises:
        GrammarError: an unknown operator, a negative or infinite weight, all weights 0, a
            duplicate probability outside [0, 1), unknown domains or min_occurrences < 1.
    """

    def __init__(
        self,
        operator_weights: Mapping[str, float] | None = None,
        can_follow: CanFollow | None = None,
        duplicate_probability: float = DEFAULT_DUPLICATE_PROBABILITY,
        min_occurrences: int = 1,
        domains: str = "reversible",
        distinct: bool = True,
    ) -> None:
        weights = dict.fromkeys(OPERATORS, 1.0)
        for name, weight in (operator_weights or {}).items():
            if name not in weights:
                raise GrammarError(f"unknown operator {name!r} (one of {OPERATORS})")
            weights[name] = float(weight)
            if not 0.0 <= weights[name] < math.inf:
                raise GrammarError(f"operator weight of {name} must be >= 0, got {weight}")
        if not any(weights.values()):
            raise GrammarError("every operator weight is 0: nothing could ever be proposed")
        if not 0.0 <= duplicate_probability < 1.0:
            raise GrammarError("duplicate_probability must be in [0, 1)")
        self._operator_weights = weights
        self._duplicate_probability = duplicate_probability
        self._rules = DomainRules(
            domains, can_follow, min_occurrences, duplicate_probability > 0.0, distinct
        )
        self._probabilities: dict[tuple[str, Any, Any], float] = {}
        self._domains: dict[Any, Domains] = {}
        self._mixtures: dict[Any, dict[str, float]] = {}

    # The settings are read-only: the caches depend on them.
    @property
    def operator_weights(self) -> dict[str, float]:
        """eta_op of every operator (a copy)."""
        return dict(self._operator_weights)

    @property
    def rules(self) -> DomainRules:
        """How this proposal's domains are computed."""
        return self._rules

    @property
    def can_follow(self) -> CanFollow | None:
        return self._rules.can_follow

    @property
    def min_occurrences(self) -> int:
        return self._rules.min_occurrences

    @property
    def distinct(self) -> bool:
        return self._rules.distinct

    @property
    def duplicate_probability(self) -> float:
        return self._duplicate_probability

    # -- domains and the mixture ----------------------------------------------------------------

    def domains(self, structure: Structure) -> Domains:
        """The operator domains of ``structure`` (:mod:`grammar.domains`)."""
        key = structure.named_key
        found = self._domains.get(key)
        if found is None:
            if len(self._domains) > _CACHE_LIMIT:
                self._domains.clear()
            found = self._domains[key] = self.rules.domains(structure)
        return found

    def operator_probabilities(self, structure: Structure) -> dict[str, float]:
        """Eq. (10): ``p(op | G)`` for every operator."""
        key = structure.named_key
        found = self._mixtures.get(key)
        if found is None:
            domains = self.domains(structure)
            raw = {
                op: self._operator_weights[op] if domains.size(op) > 0 else 0.0 for op in OPERATORS
            }
            total = sum(raw.values())
            if total <= 0:
                found = dict.fromkeys(OPERATORS, 0.0)
            else:
                found = {op: weight / total for op, weight in raw.items()}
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
        weights = np.array([probabilities[op] for op in OPERATORS])
        if weights.sum() <= 0:
            return Proposal(
                "none", structure, "no operator can be applied", -math.inf, -math.inf, "none"
            )
        operator = OPERATORS[int(rng.choice(len(OPERATORS), p=weights / weights.sum()))]
        domains = self.domains(structure)
        if operator == "merge":
            first, second = domains.merge[int(rng.integers(len(domains.merge)))]
            proposed = merge(structure, first, second)
            description = f"merge({first}, {second})"
        elif operator == "chunk":
            sequence = domains.chunk[int(rng.integers(len(domains.chunk)))]
            proposed = chunk(structure, sequence)
            description = f"chunk({' '.join(sequence)})"
        elif operator == "insert":
            target = domains.insert[int(rng.integers(len(domains.insert)))]
            proposed = insert(structure, target)
            description = f"insert({target})"
        else:
            target = domains.split[int(rng.integers(len(domains.split)))]
            involved = involved_productions(structure, target)
            counts = [(lhs == target, rhs.count(target)) for lhs, rhs in involved]
            description = f"split({target})"
            variants = self._sample_split(counts, rng)
            if variants is None:
                return Proposal(
                    "split", structure, "no usable split", -math.inf, -math.inf, description
                )
            proposed = split(structure, target, variants)
        problem = structure_problem(proposed, self.distinct)
        if problem is not None:
            return Proposal(operator, proposed, problem, -math.inf, -math.inf, description)
        return Proposal(
            operator,
            proposed,
            None,
            self.log_probability(operator, structure, proposed),
            self.log_probability(REVERSE[operator], proposed, structure),
            description,
        )

    def _sample_variants(self, count: int, rng: np.random.Generator) -> tuple[int, ...]:
        if count == 1:
            return (0,)
        if rng.random() < self.duplicate_probability:
            first = int(rng.integers(count))
            second = int(rng.integers(count - 1))
            return (first, second + (second >= first))
        return (int(rng.integers(count)),)

    def _sample_split(
        self, counts: list[tuple[bool, int]], rng: np.random.Generator
    ) -> list[tuple[int, ...]] | None:
        """Variants for each involved production ``(own, occurrences)``, drawn independently
        and conditioned (by rejection) on both new nonterminals having a production and an
        occurrence; None if that has probability 0."""
        if split_condition_probability(counts, self._duplicate_probability) <= 0.0:
            return None
        sizes = [(2 if own else 1) << n for own, n in counts]
        for _ in range(1_000_000):
            variants = [self._sample_variants(size, rng) for size in sizes]
            if split_is_usable(counts, variants):
                return variants
        return None  # pragma: no cover - only for absurdly small condition probabilities

    # -- exact probabilities -------------------------------------------------------------------

    def log_probability(self, operator: str, source: Structure, target: Structure) -> float:
        """log q(target, operator | source): total over every choice that gives ``target``."""
        cache_key = (operator, source.key, target.key)
        found = self._probabilities.get(cache_key)
        if found is not None:
            return found
        mixture = self.operator_probabilities(source)[operator]
        value = -math.inf
        if mixture > 0.0 and structure_problem(target, self.distinct) is None:
            component = getattr(self, f"_q_{operator}")(source, target)
            if component > 0.0:
                value = math.log(mixture) + math.log(component)
        if len(self._probabilities) > _CACHE_LIMIT:
            self._probabilities.clear()
        self._probabilities[cache_key] = value
        return value

    def _q_merge(self, source: Structure, target: Structure) -> float:
        pairs = self.domains(source).merge
        wanted = skeleton_sets(target)
        skeletons = rule_skeletons(source)
        hits = sum(
            1
            for a, b in pairs
            if skeletons[a] | skeletons[b] in wanted and merge(source, a, b).key == target.key
        )
        return hits / len(pairs)

    def _q_split(self, source: Structure, target: Structure) -> float:
        """Every ordered pair (A_j, A_k) of ``target`` whose merge gives back ``source``."""
        splittable = self.domains(source).split
        domain_size = len(splittable)
        wanted = skeleton_sets(source)
        skeletons = rule_skeletons(target)
        names = [lhs for lhs in target.rules if lhs != target.start]
        total = 0.0
        for index, a in enumerate(names):
            for b in names[index + 1 :]:
                if skeletons[a] | skeletons[b] not in wanted:
                    continue
                merged_name = target.fresh_name()
                merged = merge(target, a, b, merged_name)
                if merged.key != source.key:
                    continue
                renaming = isomorphism(merged, source)
                if renaming is None or renaming[merged_name] not in splittable:
                    continue
                counts = [
                    (lhs == merged_name, rhs.count(merged_name))
                    for lhs, rhs in involved_productions(merged, merged_name)
                ]
                condition = split_condition_probability(counts, self._duplicate_probability)
                if condition > 0.0:
                    choice = self._variant_probability(target, merged, merged_name, (a, b))
                    total += 2.0 * choice / condition
        return total / domain_size if domain_size else 0.0

    def _variant_probability(
        self, split_result: Structure, merged: Structure, merged_name: str, pair: tuple[str, str]
    ) -> float:
        """The probability of the variant choices that turn ``merged`` into ``split_result``."""
        mapping = {pair[0]: merged_name, pair[1]: merged_name}
        kept: dict[tuple[str, Rhs], int] = {}
        for lhs, rhs in split_result.pairs():
            image = (mapping.get(lhs, lhs), tuple(mapping.get(s, s) for s in rhs))
            kept[image] = kept.get(image, 0) + 1
        probability = 1.0
        duplicate = self.duplicate_probability
        for lhs, rhs in involved_productions(merged, merged_name):
            count = variant_count(lhs, rhs, merged_name)
            size = kept[(lhs, rhs)]
            if count == 1:
                probability *= 1.0 if size == 1 else 0.0
            elif size == 1:
                probability *= (1.0 - duplicate) / count
            elif size == 2:
                probability *= duplicate / (count * (count - 1) / 2)
            else:
                return 0.0
        return probability

    def _q_chunk(self, source: Structure, target: Structure) -> float:
        domains = self.domains(source)
        sequences: set[Rhs] = set()
        for name in self.domains(target).insert:
            (body,) = target.rules[name]
            if len(body) < 2:
                continue
            undone = insert(target, name)
            renaming = isomorphism(undone, source)
            if renaming is None:
                continue
            sequence = tuple(renaming.get(s, s) for s in body)
            if sequence in domains.chunk_set and chunk(source, sequence).key == target.key:
                sequences.add(sequence)
        return len(sequences) / len(domains.chunk)

    def _q_insert(self, source: Structure, target: Structure) -> float:
        names = self.domains(source).insert
        hits = sum(1 for name in names if insert(source, name).key == target.key)
        return hits / len(names)
