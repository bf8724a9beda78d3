"""merge(A_j, A_k): one nonterminal with the union of their productions replaces both.

Productions that become identical collapse into one. The reverse is split
(:mod:`grammar.operators.split`).

Domain (both variants): unordered pairs of nonterminals other than START whose merge keeps every
boundary continuous (:func:`merge_domain`), kept only if the merged rule is in the split domain
of the result (two productions, two occurrences) and no production of the result has more than
two preimages (a split keeps at most two variants of a production; one without duplicates).
The ``reversible`` variant also leaves out merges whose result is not a valid grammar (most
often a merge of ``A`` with ``B`` where ``A -> B``: a unit cycle; the rule "derive alike"
excepted, for speed); the ``paper`` variant keeps them (they are rejections).

Sampler: a pair of the domain uniformly (eq. 12). Its probability is the number of pairs whose
merge gives the target, over the size of the domain.
"""

from __future__ import annotations

from typing import Any

from grammar.operators.base import DomainsOf, Move, Operator, OperatorSettings
from grammar.operators.continuity import CanFollow, boundary_sets, follow_predicate
from grammar.structure import Rhs, Structure, structure_problem


def merge(structure: Structure, first: str, second: str, name: str | None = None) -> Structure:
    """Merge two nonterminals into ``name`` (a fresh name by default)."""
    name = name or structure.fresh_name()
    mapping = {first: name, second: name}
    rules: dict[str, dict[Rhs, None]] = {}
    for lhs, rhss in structure.rules.items():
        bucket = rules.setdefault(mapping.get(lhs, lhs), {})
        for rhs in rhss:
            bucket[tuple(mapping.get(s, s) for s in rhs)] = None
    return Structure(structure.start, {lhs: tuple(b) for lhs, b in rules.items()})


def merge_domain(
    structure: Structure, can_follow: CanFollow | None = None
) -> list[tuple[str, str]]:
    """Unordered pairs of distinct nonterminals other than START that may be merged.

    Without ``can_follow`` every pair is allowed. With it, a pair ``(A_j, A_k)`` is allowed iff
    after the merge every boundary of the merged nonterminal stays continuous: every terminal that
    can end a string just before an occurrence of ``A_j`` or ``A_k`` (their *precede* sets) may be
    followed by every terminal that can begin a string of either (their *first* sets), and every
    terminal that can end a string of either (*last* sets) may be followed by every terminal that
    can come right after an occurrence of either (*follow* sets); see
    :func:`grammar.operators.continuity.boundary_sets`.
    """
    names = [lhs for lhs in structure.rules if lhs != structure.start]
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    if can_follow is None:
        return pairs
    follows = follow_predicate(can_follow)
    first, last, precede, follow = boundary_sets(structure)

    def allowed(a: str, b: str) -> bool:
        begins = first[a] | first[b]
        ends = last[a] | last[b]
        return all(follows(p, f) for p in precede[a] | precede[b] for f in begins) and all(
            follows(e, q) for e in ends for q in follow[a] | follow[b]
        )

    return [(a, b) for a, b in pairs if allowed(a, b)]


def rule_skeletons(structure: Structure) -> dict[str, frozenset[Rhs]]:
    """Every rule's productions with the nonterminals masked: a merge or split that gives a
    wanted grammar must give a rule with a wanted skeleton, which is cheap to check first."""
    rules = structure.rules
    return {
        lhs: frozenset(tuple("" if s in rules else s for s in rhs) for rhs in rhss)
        for lhs, rhss in rules.items()
    }


def skeleton_sets(structure: Structure) -> set[frozenset[Rhs]]:
    """The skeleton sets (nonterminals masked) of the rules other than START."""
    return {sk for lhs, sk in rule_skeletons(structure).items() if lhs != structure.start}


class Merge(Operator):
    """The merge operator (see the module docstring)."""

    name = "merge"
    reverse = "split"

    def domain(self, structure: Structure, settings: OperatorSettings) -> tuple[Any, ...]:
        return tuple(
            (a, b)
            for a, b in merge_domain(structure, settings.can_follow)
            if _reversible(structure, a, b, settings)
        )

    def apply(self, structure: Structure, move: Move) -> Structure:
        first, second = move.element
        return merge(structure, first, second)

    def describe(self, move: Move) -> str:
        first, second = move.element
        return f"merge({first}, {second})"

    def probability(
        self, source: Structure, target: Structure, settings: OperatorSettings, domains: DomainsOf
    ) -> float:
        pairs = domains(source)[self.name]
        wanted = skeleton_sets(target)
        skeletons = rule_skeletons(source)
        hits = sum(
            1
            for a, b in pairs
            if skeletons[a] | skeletons[b] in wanted and merge(source, a, b).key == target.key
        )
        return hits / len(pairs)


def _reversible(structure: Structure, first: str, second: str, settings: OperatorSettings) -> bool:
    """Whether a split of the result can undo the merge (and, ``reversible``, it is valid)."""
    name = structure.fresh_name()
    mapping = {first: name, second: name}
    images: dict[tuple[str, Rhs], int] = {}
    for lhs, rhs in structure.pairs():
        if lhs in mapping or first in rhs or second in rhs:
            image = (mapping.get(lhs, lhs), tuple(mapping.get(s, s) for s in rhs))
            images[image] = images.get(image, 0) + 1
    own = sum(1 for lhs, _ in images if lhs == name)
    occurrences = sum(rhs.count(name) for _, rhs in images)
    preimages = 2 if settings.duplicate_probability > 0.0 else 1
    if own < 2 or occurrences < 2 or max(images.values()) > preimages:
        return False  # the split domain of the result lacks it, or no split can undo it
    if settings.domains == "paper":
        return True
    # Leave out merges to invalid grammars (unit cycles, unreachable rules); the rule
    # "derive alike" is left to the rejection (checking it costs a canonical key per pair).
    return structure_problem(merge(structure, first, second, name), distinct=False) is None
