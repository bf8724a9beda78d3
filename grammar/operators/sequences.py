"""Sequences inside productions, shared by chunk and insert (each undoes the other).

Chunk replaces a sequence by a new nonterminal (:func:`replace_sequence`); insert replaces a
nonterminal by its only production (:func:`insert`, here rather than in
:mod:`grammar.operators.insert` because chunk's proposal probability undoes chunks with it,
while insert's domain asks chunk's).
"""

from __future__ import annotations

from grammar.structure import Rhs, Structure


def replace_sequence(rhs: Rhs, sequence: Rhs, name: str) -> Rhs:
    """``rhs`` with every occurrence of ``sequence`` replaced by ``name`` (left to right)."""
    size = len(sequence)
    out: list[str] = []
    index = 0
    while index < len(rhs):
        if rhs[index : index + size] == sequence:
            out.append(name)
            index += size
        else:
            out.append(rhs[index])
            index += 1
    return tuple(out)


def sequence_occurrences(structure: Structure, sequence: Rhs) -> int:
    """Non-overlapping occurrences of ``sequence`` (as chunk replaces them, left to right)."""
    total = 0
    for rhss in structure.rules.values():
        for rhs in rhss:
            total += (len(rhs) - len(replace_sequence(rhs, sequence, ""))) // (len(sequence) - 1)
    return total


def contains(rhs: Rhs, piece: Rhs) -> bool:
    """Whether ``piece`` occurs in ``rhs`` (contiguously)."""
    size = len(piece)
    return any(rhs[i : i + size] == piece for i in range(len(rhs) - size + 1))


def insert(structure: Structure, target: str) -> Structure:
    """Replace every occurrence of ``target`` by its single production and drop its rule."""
    (body,) = structure.rules[target]
    rules: dict[str, dict[Rhs, None]] = {}
    for lhs, rhss in structure.rules.items():
        if lhs == target:
            continue
        bucket = rules.setdefault(lhs, {})
        for rhs in rhss:
            out: list[str] = []
            for symbol in rhs:
                if symbol == target:
                    out.extend(body)
                else:
                    out.append(symbol)
            bucket[tuple(out)] = None
    return Structure(structure.start, {lhs: tuple(b) for lhs, b in rules.items()})
