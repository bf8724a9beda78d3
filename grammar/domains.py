"""The operator domains Omega_op of the proposal (paper Section IV-B), in two variants.

``paper`` (``--domains paper``) takes the paper's sets:

- merge: pairs of nonterminals other than START whose merge keeps every boundary continuous
  (:func:`~grammar.operators.merge_domain`);
- split: nonterminals other than START with at least two productions that occur at least twice
  across all productions, their own included;
- chunk: every contiguous subsequence of length >= 2 of every production;
- insert: every nonterminal other than START with exactly one production.

``reversible`` (the default) has the same merge, split and insert sets and differs in chunk: a
sequence must occur at least
``min_occurrences`` times (chunking a sequence that occurs once compresses nothing), or be a
whole production of a rule with several productions (the reverse of inserting a nonterminal that
occurs once, e.g. ``START -> DEMO1`` -> ``START -> pick_far close ...``; this is what lets START
hold long productions, as in the grammar that maximises eq. 7 for tic-tac-toe); the whole
production of a rule with only that production is left out (chunking it only adds a unit chain
``A -> N -> r``, and repeating that makes the state space unbounded).

Both variants then keep only the moves that have a reverse move (paper Fig. 2: every operator
has a complementary one; a move without one is always rejected by the Hastings ratio, so it
would only waste the proposal):

- insert(A) only if chunking A's production in the result is in the result's chunk domain and
  gives back the grammar (it may not: the production may occur elsewhere, or be length 1);
- merge(A, B) only if the merged rule is in the split domain of the result and no production of
  the result has more than two preimages (a split keeps at most two variants of a production;
  one without duplicates);
- split(A) only, when a continuity relation is given, if A's own boundaries are continuous
  (the merge of the two halves is then in the merge domain of the result).

The default variant also leaves out merges and inserts whose result is not a valid grammar
(most often a merge of ``A`` with ``B`` where ``A -> B``: a unit cycle; the rule "derive alike"
excepted for merges, for speed); the paper's keeps them (they are rejections). Chunks need no
filter: the new nonterminal is always in the result's insert domain and its insertion gives back
the grammar. The proposal counts what is left (a merge
whose merged rule's boundaries grew past continuity) as an irreversible proposal.

The split domain matters most for one chain of 400 iterations: with one occurrence allowed
(this package's earlier default) about a quarter of the proposals were splits of rules used
once, almost all rejected, and one tic-tac-toe chain reached Fig. 4b's posterior on 1 of 5 seeds;
with the paper's two occurrences on 5 of 5 (README, "Reproduction").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from grammar.errors import GrammarError
from grammar.operators import (
    CanFollow,
    boundary_sets,
    chunk,
    chunk_domain,
    follow_predicate,
    insert,
    merge,
    merge_domain,
    sequence_occurrences,
)
from grammar.structure import Rhs, Structure, structure_problem

DOMAINS = ("reversible", "paper")


@dataclass(frozen=True, slots=True)
class Domains:
    """The domains of one structure (they name its nonterminals)."""

    merge: list[tuple[str, str]]
    split: list[str]
    chunk: list[Rhs]
    chunk_set: frozenset[Rhs]
    insert: list[str]

    def size(self, operator: str) -> int:
        return len(getattr(self, operator))


@dataclass(frozen=True, slots=True)
class DomainRules:
    """How the domains of a structure are computed.

    Args:
        kind: ``"reversible"`` or ``"paper"`` (see the module docstring).
        can_follow: the continuity relation (None: every merge and split allowed).
        min_occurrences: the ``reversible`` chunk's least number of occurrences.
        duplicates: whether the split may keep two variants of a production.
        distinct: the validity rule "no two nonterminals derive alike" (see
            :func:`grammar.structure.structure_problem`).

    Raises:
        GrammarError: an unknown kind or ``min_occurrences`` < 1.
    """

    kind: str = "reversible"
    can_follow: CanFollow | None = None
    min_occurrences: int = 2
    duplicates: bool = True
    distinct: bool = True

    def __post_init__(self) -> None:
        if self.kind not in DOMAINS:
            raise GrammarError(f"unknown domains {self.kind!r} (one of {', '.join(DOMAINS)})")
        if self.min_occurrences < 1:
            raise GrammarError(f"min_occurrences must be >= 1, got {self.min_occurrences}")

    # -- the unfiltered sets --------------------------------------------------------------------

    def base_chunk(self, structure: Structure) -> dict[Rhs, None]:
        if self.kind == "paper":
            return _all_subsequences(structure)
        found = chunk_domain(structure, self.min_occurrences)
        for rhss in structure.rules.values():
            if len(rhss) >= 2:
                for rhs in rhss:
                    if len(rhs) >= 2:
                        found.setdefault(rhs, None)
        return found

    def in_base_chunk(self, structure: Structure, piece: Rhs) -> bool:
        """Whether ``piece`` is in :meth:`base_chunk` (without building the whole set)."""
        if len(piece) < 2:
            return False
        if self.kind == "paper":
            return any(_contains(rhs, piece) for rhss in structure.rules.values() for rhs in rhss)
        rules = structure.rules.values()
        if any(len(rhss) >= 2 and piece in rhss for rhss in rules):
            return True
        if any(len(rhss) == 1 and rhss[0] == piece for rhss in rules):
            return False
        if self.min_occurrences <= 1:
            return any(_contains(rhs, piece) for rhss in structure.rules.values() for rhs in rhss)
        return sequence_occurrences(structure, piece) >= self.min_occurrences

    def in_base_split(self, structure: Structure, name: str) -> bool:
        if name == structure.start or len(structure.rules.get(name, ())) < 2:
            return False
        return structure.occurrences(name) >= 2

    # -- the domains ----------------------------------------------------------------------------

    def domains(self, structure: Structure) -> Domains:
        """The reversible domains of ``structure`` (see the module docstring)."""
        chunks = self.base_chunk(structure)
        follows = None if self.can_follow is None else follow_predicate(self.can_follow)
        split_names = [lhs for lhs in structure.rules if self.in_base_split(structure, lhs)]
        if follows is not None and split_names:
            sets = boundary_sets(structure)
            split_names = [name for name in split_names if _self_continuous(sets, name, follows)]
        merges = [
            (a, b)
            for a, b in merge_domain(structure, self.can_follow)
            if self._merge_reversible(structure, a, b)
        ]
        inserts = [
            lhs
            for lhs, rhss in structure.rules.items()
            if lhs != structure.start and len(rhss) == 1 and self._insert_reversible(structure, lhs)
        ]
        return Domains(merges, split_names, list(chunks), frozenset(chunks), inserts)

    def _merge_reversible(self, structure: Structure, first: str, second: str) -> bool:
        name = structure.fresh_name()
        mapping = {first: name, second: name}
        images: dict[tuple[str, Rhs], int] = {}
        for lhs, rhs in structure.pairs():
            if lhs in mapping or first in rhs or second in rhs:
                image = (mapping.get(lhs, lhs), tuple(mapping.get(s, s) for s in rhs))
                images[image] = images.get(image, 0) + 1
        own = sum(1 for lhs, _ in images if lhs == name)
        occurrences = sum(rhs.count(name) for _, rhs in images)
        if own < 2 or occurrences < 2 or max(images.values()) > (2 if self.duplicates else 1):
            return False  # the split domain of the result lacks it, or no split can undo it
        if self.kind == "paper":
            return True
        # Leave out merges to invalid grammars (unit cycles, unreachable rules); the rule
        # "derive alike" is left to the rejection (checking it costs a canonical key per pair).
        return structure_problem(merge(structure, first, second, name), distinct=False) is None

    def _insert_reversible(self, structure: Structure, target: str) -> bool:
        inserted = insert(structure, target)
        if structure_problem(inserted, self.distinct) is not None:
            return self.kind == "paper"
        (body,) = structure.rules[target]
        if not self.in_base_chunk(inserted, body):
            return False
        return chunk(inserted, body).key == structure.key


def _contains(rhs: Rhs, piece: Rhs) -> bool:
    size = len(piece)
    return any(rhs[i : i + size] == piece for i in range(len(rhs) - size + 1))


def _all_subsequences(structure: Structure) -> dict[Rhs, None]:
    found: dict[Rhs, None] = {}
    for rhss in structure.rules.values():
        for rhs in rhss:
            for begin in range(len(rhs) - 1):
                for end in range(begin + 2, len(rhs) + 1):
                    found.setdefault(rhs[begin:end], None)
    return found


def _self_continuous(
    sets: tuple[dict[str, set[str]], ...], name: str, follows: Callable[[str, str], bool]
) -> bool:
    """Whether every terminal before an occurrence of ``name`` may be followed by every terminal
    that begins it, and every terminal that ends it by every terminal after an occurrence."""
    first, last, precede, follow = sets
    return all(follows(p, f) for p in precede[name] for f in first[name]) and all(
        follows(e, q) for e in last[name] for q in follow[name]
    )
