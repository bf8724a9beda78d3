"""insert(A): every occurrence of ``A`` (which has one production) is replaced by that production.

``A``'s rule is removed. The reverse is chunk (:mod:`grammar.operators.chunk`).

Domain (both variants): nonterminals other than START with exactly one production, kept only if
chunking that production in the result is in the result's chunk domain and gives back the
grammar (it may not: the production may occur elsewhere, or have one symbol). The ``reversible``
variant also leaves out inserts whose result is not a valid grammar; the ``paper`` variant
keeps them (they are rejections).

Sampler: a nonterminal of the domain uniformly (eq. 14). Its probability is the number of
nonterminals whose insertion gives the target, over the size of the domain.
"""

from __future__ import annotations

from typing import Any

from grammar.operators.base import DomainsOf, Move, Operator, OperatorSettings
from grammar.operators.chunk import chunk, in_chunk_domain
from grammar.operators.sequences import insert
from grammar.structure import Structure, structure_problem

__all__ = ["Insert", "insert"]


class Insert(Operator):
    """The insert operator (see the module docstring)."""

    name = "insert"
    reverse = "chunk"

    def domain(self, structure: Structure, settings: OperatorSettings) -> tuple[Any, ...]:
        return tuple(
            lhs
            for lhs, rhss in structure.rules.items()
            if lhs != structure.start and len(rhss) == 1 and _reversible(structure, lhs, settings)
        )

    def apply(self, structure: Structure, move: Move) -> Structure:
        return insert(structure, move.element)

    def probability(
        self, source: Structure, target: Structure, settings: OperatorSettings, domains: DomainsOf
    ) -> float:
        names = domains(source)[self.name]
        hits = sum(1 for name in names if insert(source, name).key == target.key)
        return hits / len(names)


def _reversible(structure: Structure, target: str, settings: OperatorSettings) -> bool:
    """Whether chunk can undo the insertion of ``target`` (and, ``reversible``, it is valid)."""
    inserted = insert(structure, target)
    if structure_problem(inserted, settings.distinct) is not None:
        return settings.domains == "paper"
    (body,) = structure.rules[target]
    if not in_chunk_domain(inserted, body, settings):
        return False
    return chunk(inserted, body).key == structure.key
