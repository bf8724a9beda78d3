"""The PCFG value: productions, a start symbol, validation (paper Section III).

A grammar is the 4-tuple <A, V, R, S> of the paper with a single start symbol. A symbol is a
nonterminal iff it is the left-hand side of some production; every other symbol is a terminal.
Grammars are immutable; equality and hash ignore the order in which rules and productions are
listed, so the induction can cache by grammar.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from grammar.errors import GrammarError
from grammar.rule_graph import productive, reachable, unit_cycle

PROBABILITY_TOLERANCE = 1e-6


@dataclass(frozen=True, slots=True)
class Production:
    """One production ``lhs -> rhs [prob]``.

    Args:
        lhs: the nonterminal on the left-hand side.
        rhs: the symbols on the right-hand side, at least one (no epsilon productions).
        prob: the production's probability among the productions of ``lhs``.
    """

    lhs: str
    rhs: tuple[str, ...]
    prob: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.rhs, tuple):
            object.__setattr__(self, "rhs", tuple(self.rhs))
        if not self.rhs:
            raise GrammarError(
                f"rule {self.lhs}: empty production (epsilon is not allowed)", rule=self.lhs
            )
        if not math.isfinite(self.prob) or not 0.0 <= self.prob <= 1.0:
            raise GrammarError(
                f"rule {self.lhs} -> {' '.join(self.rhs)}: probability {self.prob!r} "
                "is outside [0, 1]",
                rule=self.lhs,
            )

    @property
    def log_prob(self) -> float:
        """The natural log of ``prob`` (-inf for 0)."""
        return math.log(self.prob) if self.prob > 0.0 else -math.inf

    def __str__(self) -> str:
        return f"{self.lhs} -> {' '.join(self.rhs)} [{self.prob!r}]"


@dataclass(frozen=True, slots=True, eq=False)
class Grammar:
    """A probabilistic context-free grammar with one start symbol.

    Construct it from productions (``Grammar(productions)``; the first production's left-hand
    side is the start symbol unless ``start`` is given). Construction validates: see
    :func:`validate`.

    Args:
        productions: every production; productions of one nonterminal keep their listed order.
        start: the start symbol; defaults to the left-hand side of the first production.

    Raises:
        GrammarError: the grammar is invalid; the message names the rule at fault.
    """

    productions: tuple[Production, ...]
    start: str = ""
    _by_lhs: Mapping[str, tuple[Production, ...]] = field(init=False, repr=False)
    _terminals: tuple[str, ...] = field(init=False, repr=False)
    _key: frozenset[tuple[str, tuple[str, ...], float]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        productions = tuple(self.productions)
        if not productions:
            raise GrammarError("a grammar needs at least one production")
        by_lhs: dict[str, list[Production]] = {}
        for production in productions:
            by_lhs.setdefault(production.lhs, []).append(production)
        start = self.start or productions[0].lhs
        if start not in by_lhs:
            raise GrammarError(f"start symbol {start!r} has no production")
        # Group by left-hand side (start first) so that printing is stable and readable.
        order = [start] + [lhs for lhs in by_lhs if lhs != start]
        grouped = tuple(p for lhs in order for p in by_lhs[lhs])
        terminals: dict[str, None] = {}
        for production in grouped:
            for symbol in production.rhs:
                if symbol not in by_lhs:
                    terminals[symbol] = None
        object.__setattr__(self, "productions", grouped)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "_by_lhs", {lhs: tuple(by_lhs[lhs]) for lhs in order})
        object.__setattr__(self, "_terminals", tuple(terminals))
        object.__setattr__(self, "_key", frozenset((p.lhs, p.rhs, p.prob) for p in grouped))
        if len(self._key) != len(grouped):
            seen: set[tuple[str, tuple[str, ...]]] = set()
            for p in grouped:
                if (p.lhs, p.rhs) in seen:
                    raise GrammarError(
                        f"rule {p.lhs}: production {' '.join(p.rhs)} is listed twice", rule=p.lhs
                    )
                seen.add((p.lhs, p.rhs))
        validate(self)

    # -- views ---------------------------------------------------------------------------------

    @property
    def nonterminals(self) -> tuple[str, ...]:
        """The nonterminals, start symbol first, then in listed order."""
        return tuple(self._by_lhs)

    @property
    def terminals(self) -> tuple[str, ...]:
        """The terminals (symbols on no left-hand side) in order of first appearance."""
        return self._terminals

    def rules(self) -> Mapping[str, tuple[Production, ...]]:
        """The productions of every nonterminal, keyed by nonterminal."""
        return self._by_lhs

    def productions_of(self, nonterminal: str) -> tuple[Production, ...]:
        """The productions whose left-hand side is ``nonterminal``.

        Raises:
            GrammarError: ``nonterminal`` is not a nonterminal of the grammar.
        """
        try:
            return self._by_lhs[nonterminal]
        except KeyError:
            raise GrammarError(f"{nonterminal!r} is not a nonterminal of the grammar") from None

    def is_nonterminal(self, symbol: str) -> bool:
        return symbol in self._by_lhs

    @property
    def structure(self) -> frozenset[tuple[str, tuple[str, ...]]]:
        """The grammar without its probabilities: a set of ``(lhs, rhs)`` pairs."""
        return frozenset((lhs, rhs) for lhs, rhs, _ in self._key)

    # -- building new grammars ----------------------------------------------------------------

    @classmethod
    def uniform(
        cls,
        rules: Mapping[str, Sequence[Sequence[str]]] | Iterable[tuple[str, Sequence[str]]],
        start: str = "",
    ) -> Grammar:
        """A grammar whose nonterminals spread their probability uniformly over productions.

        Args:
            rules: ``{lhs: [rhs, ...]}`` or an iterable of ``(lhs, rhs)`` pairs.
            start: the start symbol; defaults to the first left-hand side.
        """
        pairs: list[tuple[str, tuple[str, ...]]] = []
        if isinstance(rules, Mapping):
            for lhs, rhss in rules.items():
                pairs.extend((lhs, tuple(rhs)) for rhs in rhss)
        else:
            pairs = [(lhs, tuple(rhs)) for lhs, rhs in rules]
        counts: dict[str, int] = {}
        for lhs, _ in pairs:
            counts[lhs] = counts.get(lhs, 0) + 1
        return cls(tuple(Production(lhs, rhs, 1.0 / counts[lhs]) for lhs, rhs in pairs), start)

    # -- value semantics -----------------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Grammar):
            return NotImplemented
        return self.start == other.start and self._key == other._key

    def __hash__(self) -> int:
        return hash((self.start, self._key))

    def __str__(self) -> str:
        """The grammar in the text format (``grammar.text``), one line per nonterminal, exact
        probabilities: ``MOVE -> pick_near TO [0.4] | pick_far TO [0.6]``."""
        lines = []
        for lhs, productions in self.rules().items():
            alternatives = " | ".join(f"{' '.join(p.rhs)} [{p.prob!r}]" for p in productions)
            lines.append(f"{lhs} -> {alternatives}")
        return "\n".join(lines) + "\n"

    def __repr__(self) -> str:
        return f"Grammar({len(self._by_lhs)} rules, {len(self.productions)} productions)"


def validate(grammar: Grammar) -> None:
    """Check the invariants the parser relies on.

    Checks: probabilities of each nonterminal sum to 1 (within ``PROBABILITY_TOLERANCE``); every
    nonterminal is reachable from the start symbol and derives some terminal string; there is no
    cycle of unit productions (A -> B, B -> A, or A -> A), which would give infinitely many
    parse trees. Probabilities in [0, 1] and non-empty productions are checked by
    :class:`Production`.

    Raises:
        GrammarError: naming the first rule at fault.
    """
    rules = grammar.rules()
    for lhs, productions in rules.items():
        total = math.fsum(p.prob for p in productions)
        if abs(total - 1.0) > PROBABILITY_TOLERANCE:
            raise GrammarError(f"rule {lhs}: probabilities sum to {total:.9g}, not 1", rule=lhs)

    graph = {lhs: [p.rhs for p in productions] for lhs, productions in rules.items()}
    seen = set(reachable(grammar.start, graph))
    for lhs in rules:
        if lhs not in seen:
            raise GrammarError(
                f"rule {lhs}: unreachable from the start symbol {grammar.start}", rule=lhs
            )
    derives = productive(graph)
    for lhs in rules:
        if lhs not in derives:
            raise GrammarError(f"rule {lhs}: derives no terminal string", rule=lhs)
    cycle = unit_cycle(graph)
    if cycle:
        raise GrammarError(
            "unit-production cycle " + " -> ".join(cycle) + " gives infinitely many parse trees",
            rule=cycle[0],
        )
