"""split(A_i): the inverse of merge (:mod:`grammar.operators.merge`).

Every production that involves ``A_i`` (as left-hand side or on the right) has *variants*: a
choice of ``A_j``/``A_k`` for its left-hand side (if it is ``A_i``) and for each occurrence of
``A_i``. A split keeps a non-empty set of variants of each such production. With one variant each
this is the paper's split; keeping two variants undoes a merge under which two productions
collapsed (``START -> D1 | D2`` merged to ``START -> M``), which the paper's split cannot undo.

Domain (both variants): nonterminals other than START with at least two productions that occur
at least twice across all productions, their own included; when a continuity relation is given,
only those whose own boundaries are continuous (the merge of the two halves is then in the merge
domain of the result).

Sampler: a nonterminal of the domain uniformly; then, independently for each production it
involves (with ``V`` variants): with probability ``1 - duplicate`` one variant uniformly
(probability ``(1 - duplicate) / V`` each), else two distinct variants uniformly
(``duplicate / C(V, 2)`` each); a production with ``V = 1`` is kept as is. This replaces the
hypergeometric terms of eq. (11), which describe no concrete sampler: with one variant per
production it is the paper's split (productions and occurrences assigned to ``A_j``/``A_k``
independently and uniformly). The draw is conditioned, by rejection, on both ``A_j`` and ``A_k``
getting a production and an occurrence; the probability divides by that condition's probability
(:mod:`grammar.operators.split_choice`). A split where the condition is impossible is a
rejection. The probability of a target sums over every ordered pair ``(A_j, A_k)`` of the target
whose merge gives back the source (each order is its own choice).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

import numpy as np

from grammar.operators.base import DomainsOf, Move, Operator, OperatorSettings
from grammar.operators.continuity import boundary_sets, follow_predicate, self_continuous
from grammar.operators.merge import merge, rule_skeletons, skeleton_sets
from grammar.operators.split_choice import split_condition_probability, split_is_usable
from grammar.structure import Rhs, Structure, isomorphism


def involved_productions(structure: Structure, target: str) -> list[tuple[str, Rhs]]:
    """The productions a split of ``target`` rewrites: its own and those that mention it."""
    return [(lhs, rhs) for lhs, rhs in structure.pairs() if lhs == target or target in rhs]


def variant_count(lhs: str, rhs: Rhs, target: str) -> int:
    """How many variants a production has in a split of ``target``."""
    return (2 if lhs == target else 1) << rhs.count(target)


def apply_variant(
    lhs: str, rhs: Rhs, target: str, variant: int, names: tuple[str, str]
) -> tuple[str, Rhs]:
    """Variant ``variant`` of a production: bit 0 picks the left-hand side (own productions),
    the following bits pick ``names[0]``/``names[1]`` for each occurrence, left to right."""
    if lhs == target:
        lhs = names[variant & 1]
        variant >>= 1
    out = []
    for symbol in rhs:
        if symbol == target:
            out.append(names[variant & 1])
            variant >>= 1
        else:
            out.append(symbol)
    return lhs, tuple(out)


def split(
    structure: Structure,
    target: str,
    variants: Sequence[Iterable[int]],
    names: tuple[str, str] | None = None,
) -> Structure:
    """Split ``target`` keeping the given variants.

    Args:
        structure: the structure.
        target: the nonterminal to split.
        variants: for each production of :func:`involved_productions` (same order), the variant
            indices to keep (see :func:`apply_variant`).
        names: the two new names; fresh ones by default.
    """
    if names is None:
        first = structure.fresh_name()
        names = (first, structure.fresh_name([first]))
    involved = involved_productions(structure, target)
    chosen = {
        pair: [apply_variant(*pair, target, v, names) for v in vs]
        for pair, vs in zip(involved, variants, strict=True)
    }
    pairs: list[tuple[str, Rhs]] = []
    for pair in structure.pairs():
        pairs.extend(chosen.get(pair, [pair]))
    order = [structure.start]
    for lhs in structure.rules:
        order.extend(names if lhs == target else [lhs])
    rules: dict[str, dict[Rhs, None]] = {lhs: {} for lhs in dict.fromkeys(order)}
    for lhs, rhs in pairs:
        rules[lhs][rhs] = None
    return Structure(structure.start, {lhs: tuple(b) for lhs, b in rules.items()})


def _counts(structure: Structure, target: str) -> list[tuple[bool, int]]:
    """``(own, occurrences)`` of every production a split of ``target`` involves."""
    return [
        (lhs == target, rhs.count(target)) for lhs, rhs in involved_productions(structure, target)
    ]


class Split(Operator):
    """The split operator (see the module docstring)."""

    name = "split"
    reverse = "merge"

    def domain(self, structure: Structure, settings: OperatorSettings) -> tuple[Any, ...]:
        names = [
            lhs
            for lhs, rhss in structure.rules.items()
            if lhs != structure.start and len(rhss) >= 2 and structure.occurrences(lhs) >= 2
        ]
        if settings.can_follow is not None and names:
            follows = follow_predicate(settings.can_follow)
            sets = boundary_sets(structure)
            names = [name for name in names if self_continuous(sets, name, follows)]
        return tuple(names)

    def moves(
        self, structure: Structure, element: Any, settings: OperatorSettings
    ) -> Iterator[Move]:
        """Every usable choice of variants (two per production only with duplicates)."""
        counts = _counts(structure, element)
        options = []
        for own, occurrences in counts:
            size = (2 if own else 1) << occurrences
            pairs = itertools.combinations(range(size), 2) if settings.duplicate_probability else ()
            options.append([(v,) for v in range(size)] + list(pairs))
        for variants in itertools.product(*options):
            if split_is_usable(counts, list(variants)):
                yield Move(element, variants)

    def apply(self, structure: Structure, move: Move) -> Structure:
        return split(structure, move.element, move.choices)

    def sample(
        self,
        structure: Structure,
        domain: tuple[Any, ...],
        rng: np.random.Generator,
        settings: OperatorSettings,
    ) -> Move:
        target = domain[int(rng.integers(len(domain)))]
        variants = _sample_split(_counts(structure, target), rng, settings.duplicate_probability)
        if variants is None:
            return Move(target, problem="no usable split")
        return Move(target, tuple(variants))

    def probability(
        self, source: Structure, target: Structure, settings: OperatorSettings, domains: DomainsOf
    ) -> float:
        """Every ordered pair (A_j, A_k) of ``target`` whose merge gives back ``source``."""
        splittable = domains(source)[self.name]
        domain_size = len(splittable)
        duplicate = settings.duplicate_probability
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
                condition = split_condition_probability(_counts(merged, merged_name), duplicate)
                if condition > 0.0:
                    choice = _variant_probability(target, merged, merged_name, (a, b), duplicate)
                    total += 2.0 * choice / condition
        return total / domain_size if domain_size else 0.0


def _sample_variants(count: int, rng: np.random.Generator, duplicate: float) -> tuple[int, ...]:
    if count == 1:
        return (0,)
    if rng.random() < duplicate:
        first = int(rng.integers(count))
        second = int(rng.integers(count - 1))
        return (first, second + (second >= first))
    return (int(rng.integers(count)),)


def _sample_split(
    counts: list[tuple[bool, int]], rng: np.random.Generator, duplicate: float
) -> list[tuple[int, ...]] | None:
    """Variants for each involved production ``(own, occurrences)``, drawn independently and
    conditioned (by rejection) on both new nonterminals having a production and an occurrence;
    None if that has probability 0."""
    if split_condition_probability(counts, duplicate) <= 0.0:
        return None
    sizes = [(2 if own else 1) << n for own, n in counts]
    for _ in range(1_000_000):
        variants = [_sample_variants(size, rng, duplicate) for size in sizes]
        if split_is_usable(counts, variants):
            return variants
    return None  # pragma: no cover - only for absurdly small condition probabilities


def _variant_probability(
    split_result: Structure,
    merged: Structure,
    merged_name: str,
    pair: tuple[str, str],
    duplicate: float,
) -> float:
    """The probability of the variant choices that turn ``merged`` into ``split_result``."""
    mapping = {pair[0]: merged_name, pair[1]: merged_name}
    kept: dict[tuple[str, Rhs], int] = {}
    for lhs, rhs in split_result.pairs():
        image = (mapping.get(lhs, lhs), tuple(mapping.get(s, s) for s in rhs))
        kept[image] = kept.get(image, 0) + 1
    probability = 1.0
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
