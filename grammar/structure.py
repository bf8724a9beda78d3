"""Grammar structures for the induction: rules without probabilities, canonical keys, validity.

The induction (paper Section IV-B) moves between grammar *structures*: the probabilities are
re-estimated for every new structure, so an operator only has to produce rules. Two structures
that differ only in the names of their nonterminals (START excepted) are the same state of the
Markov chain; :attr:`Structure.key` is a canonical form that identifies them.

The key comes from colour refinement (Weisfeiler-Lehman): every nonterminal starts with a colour
from its terminal skeleton (and whether it is START), and is then repeatedly recoloured by the
set of its productions written in the colours of their symbols. The refinement is name-free, so
isomorphic structures get the same key. When the final colouring gives every nonterminal its own
colour ("discrete"), equal keys also imply isomorphism, and the colours give the isomorphism.
A structure whose colouring is not discrete has nonterminals that the refinement cannot tell
apart (e.g. ``A -> x y`` and ``B -> x y``, which derive exactly alike); its key is then the
smallest renamed form over individualisation-refinement (the textbook canonical-labelling search:
individualise each member of the first tied colour class in turn, refine, recurse), so equal keys
mean isomorphic structures in both cases. :func:`structure_problem` declares such structures
invalid by default (``distinct=True``, a rule not in the paper; ``distinct=False`` drops it).

Terminals enter the key by name, so keys are the same in every process.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from grammar.model import Grammar
from grammar.rule_graph import productive, reachable, unit_cycle

Rhs = tuple[str, ...]

_NONTERMINAL = (1, -1)
"""A nonterminal in a terminal skeleton; terminals are ``(0, name)``."""


def _symbol(symbol: str, colors: Mapping[str, int]) -> tuple[int, Any]:
    color = colors.get(symbol)
    return (0, symbol) if color is None else (1, color)


@dataclass(frozen=True, slots=True, eq=False)
class Structure:
    """The rules of a grammar without probabilities.

    Args:
        start: the start symbol.
        rules: ``{lhs: (rhs, ...)}`` in a fixed order, start first; productions of a rule are
            distinct and listed in a fixed order (the order makes runs reproducible).
    """

    start: str
    rules: Mapping[str, tuple[Rhs, ...]]
    _key: Any = field(init=False, default=None, repr=False)
    _colors: Any = field(init=False, default=None, repr=False)
    memo: dict[str, Any] = field(init=False, default_factory=dict, repr=False, compare=False)
    """Per-object cache of derived data (its validity problem, see :func:`structure_problem`)."""

    @classmethod
    def from_grammar(cls, grammar: Grammar) -> Structure:
        rules = {lhs: tuple(p.rhs for p in prods) for lhs, prods in grammar.rules().items()}
        return cls(grammar.start, rules)

    def to_grammar(self) -> Grammar:
        """The grammar with uniform probabilities per nonterminal.

        Raises:
            GrammarError: the structure is not a valid grammar.
        """
        return Grammar.uniform(
            [(lhs, rhs) for lhs, rhss in self.rules.items() for rhs in rhss], self.start
        )

    @property
    def nonterminals(self) -> tuple[str, ...]:
        return tuple(self.rules)

    def pairs(self) -> list[tuple[str, Rhs]]:
        """Every production as ``(lhs, rhs)`` in order."""
        return [(lhs, rhs) for lhs, rhss in self.rules.items() for rhs in rhss]

    def occurrences(self, symbol: str) -> int:
        """How often ``symbol`` occurs across all right-hand sides."""
        return sum(rhs.count(symbol) for rhss in self.rules.values() for rhs in rhss)

    def fresh_name(self, taken: Iterable[str] = ()) -> str:
        """The first name ``N1, N2, ...`` used by no symbol of the structure (nor in ``taken``)."""
        used = set(self.rules) | set(taken)
        for rhss in self.rules.values():
            for rhs in rhss:
                used.update(rhs)
        index = 1
        while f"N{index}" in used:
            index += 1
        return f"N{index}"

    # -- canonical form -------------------------------------------------------------------------

    def _refine(self) -> None:
        rules = self.rules
        skeletons = {
            name: tuple(
                sorted(tuple(_NONTERMINAL if s in rules else (0, s) for s in rhs) for rhs in rhss)
            )
            for name, rhss in rules.items()
        }
        signatures: dict[str, Any] = {
            name: (name == self.start, skeleton) for name, skeleton in skeletons.items()
        }
        colors, signatures = _refine_colors(rules, _rank(signatures))
        key: Any = tuple(sorted(signatures.values()))
        if len(set(colors.values())) < len(rules):
            form, order = _canonical_form(rules, colors)
            key = ("individualised", form)
            colors = order
        object.__setattr__(self, "_colors", colors)
        object.__setattr__(self, "_key", key)

    @property
    def key(self) -> Any:
        """A hashable canonical form: equal for structures equal up to renaming nonterminals."""
        if self._key is None:
            self._refine()
        return self._key

    @property
    def colors(self) -> Mapping[str, int]:
        """The canonical colour of every nonterminal (see the module docstring); for a structure
        that is not discrete, its position in the canonical order found by individualisation."""
        if self._colors is None:
            self._refine()
        return self._colors

    @property
    def is_discrete(self) -> bool:
        """Whether colour refinement alone gives every nonterminal its own colour."""
        return not (isinstance(self.key, tuple) and self.key[:1] == ("individualised",))

    @property
    def named_key(self) -> tuple[str, tuple[tuple[str, tuple[Rhs, ...]], ...]]:
        """The structure with its names (hashable): the key of name-dependent caches."""
        return (self.start, tuple(self.rules.items()))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Structure):
            return NotImplemented
        return self.key == other.key

    def __hash__(self) -> int:
        return hash(self.key)

    def __str__(self) -> str:
        return "\n".join(
            f"{lhs} -> " + " | ".join(" ".join(rhs) for rhs in rhss)
            for lhs, rhss in self.rules.items()
        )


def _rank(signatures: Mapping[str, Any]) -> dict[str, int]:
    order = {signature: index for index, signature in enumerate(sorted(set(signatures.values())))}
    return {name: order[signature] for name, signature in signatures.items()}


def _refine_colors(
    rules: Mapping[str, tuple[Rhs, ...]], colors: dict[str, int]
) -> tuple[dict[str, int], dict[str, Any]]:
    """Colour refinement from ``colors`` until the number of colours is stable."""
    count = len(set(colors.values()))
    while True:
        signatures = {
            name: (
                colors[name],
                tuple(sorted(tuple(_symbol(s, colors) for s in rhs) for rhs in rhss)),
            )
            for name, rhss in rules.items()
        }
        colors = _rank(signatures)
        new_count = len(set(colors.values()))
        if new_count == count:
            return colors, signatures
        count = new_count


def _canonical_form(
    rules: Mapping[str, tuple[Rhs, ...]], colors: dict[str, int]
) -> tuple[Any, dict[str, int]]:
    """The smallest renamed form over individualisation-refinement, and its order."""
    if len(set(colors.values())) == len(rules):
        form = tuple(
            sorted(
                (
                    colors[name],
                    tuple(sorted(tuple(_symbol(s, colors) for s in rhs) for rhs in rhss)),
                )
                for name, rhss in rules.items()
            )
        )
        return form, colors
    sizes: dict[int, int] = {}
    for color in colors.values():
        sizes[color] = sizes.get(color, 0) + 1
    tied = min(color for color, size in sizes.items() if size > 1)
    best: tuple[Any, dict[str, int]] | None = None
    for member in sorted(name for name, color in colors.items() if color == tied):
        # Individualise ``member``: it alone keeps the tied colour, the rest of the class moves
        # just above it (ranks are doubled so that the new colour fits in between).
        start = {
            name: 2 * color + (name != member and color == tied) for name, color in colors.items()
        }
        refined, _ = _refine_colors(rules, _rank(start))
        found = _canonical_form(rules, refined)
        if best is None or found[0] < best[0]:
            best = found
    assert best is not None
    return best


def isomorphism(source: Structure, target: Structure) -> dict[str, str] | None:
    """The renaming of nonterminals that turns ``source`` into ``target``, or None."""
    if source.key != target.key:
        return None
    by_color = {color: name for name, color in target.colors.items()}
    return {name: by_color[color] for name, color in source.colors.items()}


def structure_problem(structure: Structure, distinct: bool = True) -> str | None:
    """Why ``structure`` is not a valid state of the induction, or None if it is.

    A valid structure: has START; every rule has a production and every production a symbol;
    every nonterminal is reachable from START and derives a terminal string; there is no cycle of
    unit productions; and, with ``distinct`` (the default, not a rule of the paper), no two
    nonterminals derive exactly alike (a discrete canonical colouring). The answer is memoised on
    the structure.
    """
    if "problem" not in structure.memo:
        structure.memo["problem"] = _problem(structure)
    found: str | None = structure.memo["problem"]
    if found is None and distinct and not structure.is_discrete:
        return "two nonterminals derive exactly alike"
    return found


def _problem(structure: Structure) -> str | None:
    rules = structure.rules
    if structure.start not in rules:
        return f"start symbol {structure.start} has no rule"
    for lhs, rhss in rules.items():
        if not rhss:
            return f"rule {lhs} has no production"
        if any(not rhs for rhs in rhss):
            return f"rule {lhs} has an empty production"
    found = set(reachable(structure.start, rules))
    if len(found) != len(rules):
        missing = next(lhs for lhs in rules if lhs not in found)
        return f"rule {missing} is unreachable from {structure.start}"
    derives = productive(rules)
    if len(derives) != len(rules):
        barren = next(lhs for lhs in rules if lhs not in derives)
        return f"rule {barren} derives no terminal string"
    cycle = unit_cycle(rules)
    if cycle:
        return "unit-production cycle " + " -> ".join(cycle)
    return None
