"""The parser's tables: one frozen value per grammar, read by the recogniser
(:mod:`grammar.earley`), the forest packer (:mod:`grammar.packing`) and the prefix code
(:mod:`grammar.prefix`).

Symbols are integer codes: nonterminals ``0..N-1`` (the start symbol is 0), terminals
``N..N+T-1``. A dotted rule is a production with a dot position, ``0 <= dot <= len(rhs)``; the
dotted rules of one production are numbered consecutively, so moving the dot one symbol to the
right adds 1 to a dotted rule, and to the key of an item holding it.

Packed keys (dictionary keys of the charts), built and split only by the methods below:

* an Earley item, a dotted rule recognised from ``start``: ``start * n_dotted + rule``;
* a constituent, a nonterminal recognised from ``start`` (up to the column that holds it):
  ``start * n_nonterminals + nonterminal``.

Everything here depends on the grammar's structure only, not on its probabilities, and is
linear in the grammar's size: FIRST sets and the unit-production order come from strongly
connected components, and the left-corner closure is not tabulated (the recogniser walks the
left corners on demand, see :meth:`grammar.earley.EarleyParser`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from grammar.model import Grammar
from grammar.rule_graph import strongly_connected_components


@dataclass(frozen=True, slots=True, eq=False)
class ParserTables:
    """The integer-coded structure of one grammar; build it with :meth:`from_grammar`.

    Args:
        grammar: the grammar coded.
        n_nonterminals: N.
        n_dotted: the number of dotted rules (sum over productions of ``len(rhs) + 1``).
        symbol_code: name -> code of every symbol.
        terminal_code: name -> code of every terminal.
        production_lhs: (n_productions,) code of each production's left-hand side.
        production_rhs: (n_productions,) codes of each production's right-hand side.
        production_first_rule: (n_productions,) the production's dotted rule with dot 0.
        productions_of: (N,) the productions of each nonterminal, in grammar order.
        rule_next: (n_dotted,) code of the symbol after the dot, -1 when the rule is complete.
        rule_production: (n_dotted,) the production of each dotted rule.
        rule_dot: (n_dotted,) the dot position of each dotted rule.
        rule_lhs: (n_dotted,) code of the left-hand side of each dotted rule.
        first: (N,) FIRST set of each nonterminal: the terminals its sentences can start with.
        left_corner_components: the strongly connected components of the left-corner graph
            (an edge ``A -> B`` when ``B`` begins a production of ``A``), each component after
            every component it reaches.
        unit_depth: (N,) 0 for a nonterminal without unit productions to nonterminals, else 1 +
            the deepest of those below it. ``A -> B`` implies ``unit_depth[A] > unit_depth[B]``:
            the one unit-production order, in which constituents of one span are completed and
            packed (unit cycles are invalid, so it exists).
        max_unit_depth: the largest unit depth.
    """

    grammar: Grammar
    n_nonterminals: int
    n_dotted: int
    symbol_code: Mapping[str, int]
    terminal_code: Mapping[str, int]
    production_lhs: tuple[int, ...]
    production_rhs: tuple[tuple[int, ...], ...]
    production_first_rule: tuple[int, ...]
    productions_of: tuple[tuple[int, ...], ...]
    rule_next: tuple[int, ...]
    rule_production: tuple[int, ...]
    rule_dot: tuple[int, ...]
    rule_lhs: tuple[int, ...]
    first: tuple[frozenset[int], ...]
    left_corner_components: tuple[tuple[int, ...], ...]
    unit_depth: tuple[int, ...]
    max_unit_depth: int

    @classmethod
    def from_grammar(cls, grammar: Grammar) -> ParserTables:
        """The tables of ``grammar`` (linear time in its size)."""
        nonterminals = grammar.nonterminals
        terminals = grammar.terminals
        n_nt = len(nonterminals)
        symbol_code = {s: i for i, s in enumerate(nonterminals)}
        terminal_code = {s: n_nt + i for i, s in enumerate(terminals)}
        symbol_code.update(terminal_code)

        production_lhs: list[int] = []
        production_rhs: list[tuple[int, ...]] = []
        production_first_rule: list[int] = []
        rule_next: list[int] = []
        rule_production: list[int] = []
        rule_dot: list[int] = []
        rule_lhs: list[int] = []
        productions_of: list[list[int]] = [[] for _ in range(n_nt)]
        left_corners: list[dict[int, None]] = [{} for _ in range(n_nt)]  # ordered sets
        unit_children: list[list[int]] = [[] for _ in range(n_nt)]
        for index, production in enumerate(grammar.productions):
            rhs = tuple([symbol_code[s] for s in production.rhs])
            lhs = symbol_code[production.lhs]
            production_lhs.append(lhs)
            production_rhs.append(rhs)
            production_first_rule.append(len(rule_next))
            productions_of[lhs].append(index)
            head = rhs[0]
            if head < n_nt:
                left_corners[lhs][head] = None
                if len(rhs) == 1:
                    unit_children[lhs].append(head)
            rule_next.extend(rhs)
            rule_next.append(-1)  # the complete rule
            rule_production.extend([index] * (len(rhs) + 1))
            rule_dot.extend(range(len(rhs) + 1))
            rule_lhs.extend([lhs] * (len(rhs) + 1))

        components = strongly_connected_components([list(heads) for heads in left_corners])
        # FIRST sets, children first: a component's set is its own terminal heads and the sets
        # of the components it has left corners in (no epsilon: FIRST(rhs) = FIRST(rhs[0])).
        first: list[frozenset[int]] = [frozenset()] * n_nt
        for component in components:
            found: set[int] = set()
            for z in component:
                for p in productions_of[z]:
                    head = production_rhs[p][0]
                    if head >= n_nt:
                        found.add(head)
                    else:
                        found |= first[head]
            shared = frozenset(found)
            for z in component:
                first[z] = shared

        unit_depth = [0 if not children else -1 for children in unit_children]
        for root, depth in enumerate(unit_depth):
            if depth >= 0:
                continue
            stack = [root]  # unit productions are acyclic (validated): a plain memoised walk
            while stack:
                z = stack[-1]
                pending = [y for y in unit_children[z] if unit_depth[y] < 0]
                if pending:
                    stack.extend(pending)
                    continue
                stack.pop()
                unit_depth[z] = 1 + max(unit_depth[y] for y in unit_children[z])

        return cls(
            grammar=grammar,
            n_nonterminals=n_nt,
            n_dotted=len(rule_next),
            symbol_code=symbol_code,
            terminal_code=terminal_code,
            production_lhs=tuple(production_lhs),
            production_rhs=tuple(production_rhs),
            production_first_rule=tuple(production_first_rule),
            productions_of=tuple(tuple(prods) for prods in productions_of),
            rule_next=tuple(rule_next),
            rule_production=tuple(rule_production),
            rule_dot=tuple(rule_dot),
            rule_lhs=tuple(rule_lhs),
            first=tuple(first),
            left_corner_components=tuple(tuple(c) for c in components),
            unit_depth=tuple(unit_depth),
            max_unit_depth=max(unit_depth),
        )

    # -- packed keys -------------------------------------------------------------------------

    def item_key(self, start: int, rule: int) -> int:
        """The key of the item ``(rule, start)``."""
        return start * self.n_dotted + rule

    def split_item(self, key: int) -> tuple[int, int]:
        """``(start, rule)`` of an item key."""
        return divmod(key, self.n_dotted)

    def item_rule(self, key: int) -> int:
        """The dotted rule of an item key."""
        return key % self.n_dotted

    def split_constituent(self, key: int) -> tuple[int, int]:
        """``(start, nonterminal)`` of a constituent key."""
        return divmod(key, self.n_nonterminals)

    def constituent_order(self, key: int) -> tuple[int, int]:
        """Sort key of a constituent in a column: by decreasing start, then by unit depth (an
        order in which each constituent follows those it may be a unit production of)."""
        start, nonterminal = divmod(key, self.n_nonterminals)
        return -start, self.unit_depth[nonterminal]

    def completed(self, key: int) -> int:
        """The constituent key of a complete item: its left-hand side from its start."""
        start, rule = divmod(key, self.n_dotted)
        return start * self.n_nonterminals + self.rule_lhs[rule]

    # -- symbols -----------------------------------------------------------------------------

    def not_a_terminal(self, symbol: str, position: int) -> str:
        """The message for a sequence symbol that is not a terminal (``position`` from 1)."""
        kind = "a nonterminal, not a terminal" if symbol in self.symbol_code else "not a terminal"
        return f"symbol {symbol!r} at position {position} is {kind} of the grammar"

    def __repr__(self) -> str:
        return (
            f"ParserTables({self.n_nonterminals} nonterminals, "
            f"{len(self.terminal_code)} terminals, "
            f"{len(self.production_lhs)} productions, {self.n_dotted} dotted rules)"
        )
