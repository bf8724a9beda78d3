"""A probabilistic Earley parser for PCFGs in any form (Earley 1970; Stolcke 1995).

No conversion to a normal form: productions of any length, unit productions, left and right
recursion and ambiguity are parsed as written. The grammar model forbids epsilon productions and
unit cycles, so every sequence has finitely many parse trees and the packed forest is a DAG.

* :meth:`EarleyParser.parse` recognises a sequence structurally (integer-coded symbols,
  lookahead-filtered prediction) and packs its parse trees into a :class:`ParseForest`, on which
  inside probabilities, parse counts, the Viterbi tree and expected rule counts are computed.
  The forest depends only on the grammar's structure, so EM rounds reuse it.
* :meth:`EarleyParser.prefix_state` runs Stolcke's forward/inner recursion (prefix
  probabilities, next-terminal distributions) incrementally, one column per terminal:
  see :mod:`grammar.prefix`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from grammar.errors import GrammarError
from grammar.forest import ParseForest
from grammar.model import Grammar, Production
from grammar.packing import pack_forest
from grammar.prefix import END, ImpossiblePrefixError, PrefixState, PrefixTables

__all__ = [
    "END",
    "EarleyItem",
    "EarleyParser",
    "ImpossiblePrefixError",
    "ParseForest",
    "PrefixState",
]


@dataclass(frozen=True, slots=True)
class EarleyItem:
    """A dotted production with its start position, printed like lark: ``TO -> LEFT . home (3)``.

    Args:
        production: the production.
        dot: how many right-hand-side symbols are recognised, ``0 <= dot <= len(rhs)``.
        start: the input position where the production's recognition began.
    """

    production: Production
    dot: int
    start: int

    @property
    def is_complete(self) -> bool:
        return self.dot == len(self.production.rhs)

    def __str__(self) -> str:
        rhs = self.production.rhs
        symbols = " ".join([*rhs[: self.dot], ".", *rhs[self.dot :]])
        return f"{self.production.lhs} -> {symbols} ({self.start})"


class EarleyParser:
    """Parser tables for one grammar, reusable for any number of sequences.

    Nonterminals are coded ``0..N-1`` (the start symbol is 0), terminals ``N..N+T-1``. A dotted
    rule is a production with a dot position; an Earley item is a dotted rule and a start.

    Args:
        grammar: the PCFG.
    """

    def __init__(self, grammar: Grammar) -> None:
        self.grammar = grammar
        self.productions = grammar.productions
        nonterminals = grammar.nonterminals
        terminals = grammar.terminals
        n_nt = len(nonterminals)
        self.n_nonterminals = n_nt
        self.symbol_code = {s: i for i, s in enumerate(nonterminals)}
        self.symbol_code.update({s: n_nt + i for i, s in enumerate(terminals)})
        self.terminal_code = {s: n_nt + i for i, s in enumerate(terminals)}
        self.symbol_name = [*nonterminals, *terminals]
        code = self.symbol_code

        self.prod_lhs: list[int] = []
        self.prod_rhs: list[tuple[int, ...]] = []
        self.prod_first_dr: list[int] = []
        self.dr_next: list[int] = []  # code of the symbol after the dot, -1 when complete
        self.dr_prod: list[int] = []
        self.dr_dot: list[int] = []
        self.dr_lhs: list[int] = []
        for index, production in enumerate(self.productions):
            rhs = tuple(code[s] for s in production.rhs)
            lhs = code[production.lhs]
            self.prod_lhs.append(lhs)
            self.prod_rhs.append(rhs)
            self.prod_first_dr.append(len(self.dr_next))
            for dot in range(len(rhs) + 1):
                self.dr_next.append(rhs[dot] if dot < len(rhs) else -1)
                self.dr_prod.append(index)
                self.dr_dot.append(dot)
                self.dr_lhs.append(lhs)
        self.n_dotted = len(self.dr_next)

        self.prods_of: list[list[int]] = [[] for _ in range(n_nt)]
        for index, lhs in enumerate(self.prod_lhs):
            self.prods_of[lhs].append(index)
        # FIRST sets (no epsilon: FIRST of a right-hand side is FIRST of its first symbol) and the
        # reflexive-transitive left-corner closure over nonterminals.
        first: list[set[int]] = [set() for _ in range(n_nt)]
        changed = True
        while changed:
            changed = False
            for index, lhs in enumerate(self.prod_lhs):
                head = self.prod_rhs[index][0]
                new = first[head] if head < n_nt else {head}
                if not new <= first[lhs]:
                    first[lhs] |= new
                    changed = True
        self.first = [frozenset(f) for f in first]
        left_corner = [[self.prod_rhs[p][0] for p in self.prods_of[z]] for z in range(n_nt)]
        closure: list[list[int]] = []
        for z in range(n_nt):
            seen = {z}
            frontier = [z]
            while frontier:
                for y in left_corner[frontier.pop()]:
                    if y < n_nt and y not in seen:
                        seen.add(y)
                        frontier.append(y)
            closure.append(sorted(seen))
        self.left_corner_closure = closure
        # Unit depth: 1 + the deepest unit production below a nonterminal (0 without any).
        unit_children = [
            [self.prod_rhs[p][0] for p in self.prods_of[z] if len(self.prod_rhs[p]) == 1]
            for z in range(n_nt)
        ]
        depth = [-1] * n_nt

        def unit_depth(z: int) -> int:  # no unit cycles: terminates; depth <= N
            if depth[z] < 0:
                below = [unit_depth(y) for y in unit_children[z] if y < n_nt]
                depth[z] = 1 + max(below) if below else 0
            return depth[z]

        self.unit_depth = [unit_depth(z) for z in range(n_nt)]
        self.max_unit_depth = max(self.unit_depth)
        self._predict_cache: dict[int, tuple[int, ...]] = {}
        self._prefix_tables: PrefixTables | None = None

    # -- helpers -----------------------------------------------------------------------------

    def encode(self, sequence: Sequence[str]) -> list[int]:
        """Terminal codes of a sequence.

        Raises:
            GrammarError: a symbol is not a terminal of the grammar (named, with its position).
        """
        table = self.terminal_code
        try:
            return [table[s] for s in sequence]
        except KeyError:
            pass
        for position, symbol in enumerate(sequence):
            if symbol not in table:
                kind = (
                    "a nonterminal, not a terminal"
                    if symbol in self.symbol_code
                    else "not a terminal"
                )
                raise GrammarError(
                    f"symbol {symbol!r} at position {position + 1} is {kind} of the grammar"
                ) from None
        raise AssertionError("unreachable")  # pragma: no cover

    def _predicted(self, nonterminal: int, token: int) -> tuple[int, ...]:
        """First dotted rules predicted (transitively) by ``nonterminal`` able to scan ``token``."""
        key = nonterminal * len(self.symbol_name) + token
        cached = self._predict_cache.get(key)
        if cached is None:
            n_nt = self.n_nonterminals
            rules = []
            for y in self.left_corner_closure[nonterminal]:
                for p in self.prods_of[y]:
                    head = self.prod_rhs[p][0]
                    if head == token or (head < n_nt and token in self.first[head]):
                        rules.append(self.prod_first_dr[p])
            cached = tuple(rules)
            self._predict_cache[key] = cached
        return cached

    # -- parsing -----------------------------------------------------------------------------

    def parse(self, sequence: Sequence[str]) -> ParseForest:
        """The packed parse forest of ``sequence``.

        Args:
            sequence: terminal names.

        Returns:
            The forest; empty (``parse_count == 0``, ``log_inside == -inf``) when the sequence is
            not in the language.

        Raises:
            GrammarError: a symbol is not a terminal of the grammar.
        """
        codes = self.encode(sequence)
        chart = self._recognize(codes)
        if chart is None:
            return ParseForest.empty(self.grammar, tuple(sequence))
        return pack_forest(self, tuple(sequence), codes, *chart)

    def chart(self, sequence: Sequence[str]) -> list[list[EarleyItem]]:
        """The non-predicted Earley items of each column, for inspection and debugging.

        Items are those the (lookahead-filtered) recogniser keeps; a column past a dead end is
        empty.
        """
        codes = self.encode(sequence)
        columns: list[list[EarleyItem]] = [[] for _ in range(len(codes) + 1)]
        chart = self._recognize(codes, keep_dead_ends=True)
        if chart is None:  # pragma: no cover - keep_dead_ends always returns a chart
            return columns
        items = chart[0]
        for i, column in enumerate(items):
            for key in column:
                start, dr = divmod(key, self.n_dotted)
                production = self.productions[self.dr_prod[dr]]
                columns[i].append(EarleyItem(production, self.dr_dot[dr], start))
        return columns

    def _recognize(
        self, codes: list[int], keep_dead_ends: bool = False
    ) -> tuple[list[dict[int, list[int]]], list[dict[int, list[int]]]] | None:
        """Structural Earley recognition.

        Returns:
            ``(items, constituents)`` per column: ``items[i]`` maps ``start * D + dotted_rule``
            (dot >= 1) to the split points of its last symbol; ``constituents[i]`` maps
            ``start * N + lhs`` to the complete dotted rules for that span. None when the
            sequence is not in the language.
        """
        n = len(codes)
        n_nt = self.n_nonterminals
        n_dr = self.n_dotted
        dr_next = self.dr_next
        dr_lhs = self.dr_lhs
        first = self.first
        predicted = self._predicted
        items: list[dict[int, list[int]]] = []
        constituents: list[dict[int, list[int]]] = []
        waits: list[dict[int, list[int]]] = []
        scan: list[int] = []
        for i in range(n + 1):
            token = codes[i] if i < n else -1
            col_items: dict[int, list[int]] = {}
            col_cons: dict[int, list[int]] = {}
            col_waits: dict[int, list[int]] = {}
            next_scan: list[int] = []
            worklist: list[int] = []
            items.append(col_items)
            constituents.append(col_cons)
            waits.append(col_waits)
            new_keys = []
            for key in scan:  # scanning into this column
                col_items[key + 1] = [i - 1]
                new_keys.append(key + 1)
            while True:
                for new in new_keys:
                    dr = new % n_dr
                    symbol = dr_next[dr]
                    if symbol < 0:
                        ck = (new // n_dr) * n_nt + dr_lhs[dr]
                        rules = col_cons.get(ck)
                        if rules is None:
                            col_cons[ck] = [dr]
                            worklist.append(ck)
                        else:
                            rules.append(dr)
                    elif symbol < n_nt:
                        if token in first[symbol]:
                            waiting = col_waits.get(symbol)
                            if waiting is None:
                                col_waits[symbol] = [new]
                            else:
                                waiting.append(new)
                    elif symbol == token:
                        next_scan.append(new)
                if not worklist:
                    break
                new_keys = []
                ck = worklist.pop()  # complete the constituent (lhs over start..i)
                start, lhs = divmod(ck, n_nt)
                for key in waits[start].get(lhs, ()):
                    advanced = key + 1
                    splits = col_items.get(advanced)
                    if splits is None:
                        col_items[advanced] = [start]
                        new_keys.append(advanced)
                    else:
                        splits.append(start)
            if i == n:
                break
            # Prediction with the left-corner closure, filtered by the lookahead token.
            heads = list(col_waits) if i > 0 else [0]
            rules_here: set[int] = set()
            for head in heads:
                rules_here.update(predicted(head, token))
            base = i * n_dr
            for dr in rules_here:
                symbol = dr_next[dr]
                if symbol < n_nt:
                    waiting = col_waits.get(symbol)
                    if waiting is None:
                        col_waits[symbol] = [base + dr]
                    else:
                        waiting.append(base + dr)
                else:
                    next_scan.append(base + dr)
            if not next_scan and not keep_dead_ends:
                return None
            scan = next_scan
        if 0 not in constituents[n] and not keep_dead_ends:
            return None
        return items, constituents

    # -- prefixes ----------------------------------------------------------------------------

    def _tables(self) -> PrefixTables:
        if self._prefix_tables is None:
            self._prefix_tables = PrefixTables(self)
        return self._prefix_tables

    def prefix_state(self, prefix: Sequence[str] = ()) -> PrefixState:
        """The Earley state after ``prefix``; extend it one terminal at a time.

        Raises:
            GrammarError: a symbol is not a terminal of the grammar.
        """
        state = PrefixState.initial(self._tables())
        for symbol in prefix:
            state = state.extend(symbol)
        return state

    def log_prefix_probability(self, prefix: Sequence[str]) -> float:
        """log of the total probability of the sentences that start with ``prefix``.

        0.0 for the empty prefix, -inf for a prefix no sentence starts with.

        Raises:
            GrammarError: a symbol is not a terminal of the grammar.
        """
        return self.prefix_state(prefix).log_prefix_probability

    def next_distribution(self, prefix: Sequence[str]) -> dict[str, float]:
        """P(next terminal | prefix) for every terminal, and ``"<end>"``: P(the sentence ends).

        Raises:
            ImpossiblePrefixError: no sentence (of probability > 0) starts with ``prefix``.
            GrammarError: a symbol is not a terminal of the grammar.
        """
        return self.prefix_state(prefix).next_distribution()
