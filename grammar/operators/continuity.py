"""Continuity at the boundaries of nonterminals: which terminal may follow which.

Merge is restricted by a continuity relation ("terminal b may follow terminal a", supplied by
the primitive library as a plain relation): a merged nonterminal may stand wherever either of
the two stood, so every terminal before it must be able to precede every terminal that begins
it, and so on (see :func:`grammar.operators.merge.merge_domain`). The terminal sets here are the
usual LL-style closures over the whole grammar; the start and end of a sentence impose nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping

from grammar.structure import Structure

CanFollow = Callable[[str, str], bool] | Collection[tuple[str, str]]
"""The continuity relation of merge: "terminal b may follow terminal a"."""

BoundarySets = tuple[
    dict[str, set[str]], dict[str, set[str]], dict[str, set[str]], dict[str, set[str]]
]
"""``(first, last, precede, follow)``: terminal sets of every nonterminal."""


def follow_predicate(can_follow: CanFollow) -> Callable[[str, str], bool]:
    """``can_follow`` as a predicate (a set of pairs becomes a membership test)."""
    if callable(can_follow):
        return can_follow
    allowed = frozenset(can_follow)
    return lambda a, b: (a, b) in allowed


def boundary_sets(structure: Structure) -> BoundarySets:
    """``(first, last, precede, follow)`` terminal sets of every nonterminal: the terminals that
    can begin / end a string of it, and that can come right before / after an occurrence."""
    rules = structure.rules
    first: dict[str, set[str]] = {lhs: set() for lhs in rules}
    last: dict[str, set[str]] = {lhs: set() for lhs in rules}

    def edge(symbol: str, table: Mapping[str, set[str]]) -> set[str]:
        return table[symbol] if symbol in rules else {symbol}

    changed = True
    while changed:
        changed = False
        for lhs, rhss in rules.items():
            for rhs in rhss:
                for table, symbol in ((first, rhs[0]), (last, rhs[-1])):
                    new = edge(symbol, table) - table[lhs]
                    if new:
                        table[lhs] |= new
                        changed = True
    precede: dict[str, set[str]] = {lhs: set() for lhs in rules}
    follow: dict[str, set[str]] = {lhs: set() for lhs in rules}
    changed = True
    while changed:
        changed = False
        for lhs, rhss in rules.items():
            for rhs in rhss:
                for index, symbol in enumerate(rhs):
                    if symbol not in rules:
                        continue
                    before = edge(rhs[index - 1], last) if index > 0 else precede[lhs]
                    after = edge(rhs[index + 1], first) if index + 1 < len(rhs) else follow[lhs]
                    for table, new in ((precede, before), (follow, after)):
                        if not new <= table[symbol]:
                            table[symbol] |= new
                            changed = True
    return first, last, precede, follow


def self_continuous(sets: BoundarySets, name: str, follows: Callable[[str, str], bool]) -> bool:
    """Whether every terminal before an occurrence of ``name`` may be followed by every terminal
    that begins it, and every terminal that ends it by every terminal after an occurrence."""
    first, last, precede, follow = sets
    return all(follows(p, f) for p in precede[name] for f in first[name]) and all(
        follows(e, q) for e in last[name] for q in follow[name]
    )
