"""chunk(r): a new nonterminal ``N -> r`` replaces every occurrence of the sequence ``r``.

Occurrences are replaced left to right, non-overlapping, in every production. The reverse is
insert (:mod:`grammar.operators.insert`).

Domain. ``paper``: every contiguous subsequence of length >= 2 of every production. The default
``reversible``: a sequence that occurs at least ``min_occurrences`` times (chunking a sequence
that occurs once compresses nothing), or a whole production of a rule with several productions
(the reverse of inserting a nonterminal that occurs once, e.g. ``START -> DEMO1`` ->
``START -> pick_far close ...``; this is what lets START hold long productions); never the
whole production of a rule with only that production (chunking it only adds a unit chain
``A -> N -> r``, and repeating that makes the state space unbounded). Chunks need no
reversibility filter: the new nonterminal is always in the result's insert domain and its
insertion gives back the grammar.

Sampler: a sequence of the domain uniformly (eq. 13). Its probability is the number of
sequences whose chunk gives the target, over the size of the domain.
"""

from __future__ import annotations

from typing import Any

from grammar.operators.base import DomainsOf, Move, Operator, OperatorSettings
from grammar.operators.sequences import contains, insert, replace_sequence, sequence_occurrences
from grammar.structure import Rhs, Structure, isomorphism


def chunk(structure: Structure, sequence: Rhs, name: str | None = None) -> Structure:
    """Introduce ``name -> sequence`` and replace the sequence everywhere else."""
    name = name or structure.fresh_name()
    rules: dict[str, dict[Rhs, None]] = {}
    for lhs, rhss in structure.rules.items():
        bucket = rules.setdefault(lhs, {})
        for rhs in rhss:
            bucket[replace_sequence(rhs, sequence, name)] = None
    rules[name] = {tuple(sequence): None}
    return Structure(structure.start, {lhs: tuple(b) for lhs, b in rules.items()})


def chunk_domain(structure: Structure, min_occurrences: int = 1) -> dict[Rhs, None]:
    """The distinct contiguous subsequences of length >= 2 of all productions, in order of first
    appearance, except the whole production of a nonterminal that has only that production
    (chunking it would only add a unit chain ``A -> N -> r``, and repeating that makes the state
    space unbounded: ``A -> N -> N2 -> ... -> r``). The whole production of a nonterminal with
    several productions stays in the domain: ``START -> pick_far TO | N3`` chunked at
    ``pick_far TO`` is the reverse of inserting ``N1 -> pick_far TO``. With ``min_occurrences``
    > 1 only sequences with that many (non-overlapping, left-to-right) occurrences count: the
    matching insert domain keeps the two operators each other's reverse.
    """
    whole = {rhss[0] for rhss in structure.rules.values() if len(rhss) == 1}
    counts: dict[Rhs, int] = {}
    for rhss in structure.rules.values():
        for rhs in rhss:
            for begin in range(len(rhs) - 1):
                for end in range(begin + 2, len(rhs) + 1):
                    piece = rhs[begin:end]
                    counts[piece] = counts.get(piece, 0) + 1
    if min_occurrences <= 1:
        return {piece: None for piece in counts if piece not in whole}
    # Raw counts equal the non-overlapping ones unless occurrences can overlap.
    return {
        piece: None
        for piece, count in counts.items()
        if count >= min_occurrences
        and piece not in whole
        and (not _has_border(piece) or sequence_occurrences(structure, piece) >= min_occurrences)
    }


def in_chunk_domain(structure: Structure, piece: Rhs, settings: OperatorSettings) -> bool:
    """Whether ``piece`` is in :class:`Chunk`'s domain (without building the whole set)."""
    if len(piece) < 2:
        return False
    if settings.domains == "paper":
        return any(contains(rhs, piece) for rhss in structure.rules.values() for rhs in rhss)
    rules = structure.rules.values()
    if any(len(rhss) >= 2 and piece in rhss for rhss in rules):
        return True
    if any(len(rhss) == 1 and rhss[0] == piece for rhss in rules):
        return False
    if settings.min_occurrences <= 1:
        return any(contains(rhs, piece) for rhss in structure.rules.values() for rhs in rhss)
    return sequence_occurrences(structure, piece) >= settings.min_occurrences


class Chunk(Operator):
    """The chunk operator (see the module docstring)."""

    name = "chunk"
    reverse = "insert"

    def domain(self, structure: Structure, settings: OperatorSettings) -> tuple[Any, ...]:
        if settings.domains == "paper":
            return tuple(_all_subsequences(structure))
        found = chunk_domain(structure, settings.min_occurrences)
        for rhss in structure.rules.values():
            if len(rhss) >= 2:
                for rhs in rhss:
                    if len(rhs) >= 2:
                        found.setdefault(rhs, None)
        return tuple(found)

    def apply(self, structure: Structure, move: Move) -> Structure:
        return chunk(structure, move.element)

    def describe(self, move: Move) -> str:
        return f"chunk({' '.join(move.element)})"

    def probability(
        self, source: Structure, target: Structure, settings: OperatorSettings, domains: DomainsOf
    ) -> float:
        """The sequences of the domain whose chunk gives ``target``: each is the body of a
        nonterminal of ``target`` whose insertion gives back ``source`` (a member of the reverse
        operator's domain there)."""
        sequences_of_domain = domains(source)[self.name]
        members = frozenset(sequences_of_domain)
        sequences: set[Rhs] = set()
        for name in domains(target)[self.reverse]:
            (body,) = target.rules[name]
            if len(body) < 2:
                continue
            renaming = isomorphism(insert(target, name), source)
            if renaming is None:
                continue
            sequence = tuple(renaming.get(s, s) for s in body)
            if sequence in members and chunk(source, sequence).key == target.key:
                sequences.add(sequence)
        return len(sequences) / len(sequences_of_domain)


def _all_subsequences(structure: Structure) -> dict[Rhs, None]:
    found: dict[Rhs, None] = {}
    for rhss in structure.rules.values():
        for rhs in rhss:
            for begin in range(len(rhs) - 1):
                for end in range(begin + 2, len(rhs) + 1):
                    found.setdefault(rhs[begin:end], None)
    return found


def _has_border(piece: Rhs) -> bool:
    """Whether a proper prefix equals a suffix: only then can two occurrences overlap."""
    return any(piece[:size] == piece[-size:] for size in range(1, len(piece)))
