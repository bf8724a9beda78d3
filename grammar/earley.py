"""A probabilistic Earley parser for PCFGs in any form (Earley 1970; Stolcke 1995).

No conversion to a normal form: productions of any length, unit productions, left and right
recursion and ambiguity are parsed as written. The grammar model forbids epsilon productions and
unit cycles, so every sequence has finitely many parse trees and the packed forest is a DAG.

* :class:`grammar.tables.ParserTables`, built once per grammar, is the integer-coded structure
  that the recogniser, the packer (:mod:`grammar.packing`) and the prefix code read; it alone
  builds and splits the packed chart keys.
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
from grammar.packing import Chart, pack_forest
from grammar.prefix import END, ImpossiblePrefixError, PrefixState, PrefixTables
from grammar.tables import ParserTables

__all__ = [
    "END",
    "EarleyItem",
    "EarleyParser",
    "ImpossiblePrefixError",
    "ParseForest",
    "ParserTables",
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

    def __str__(self) -> str:
        rhs = self.production.rhs
        symbols = " ".join([*rhs[: self.dot], ".", *rhs[self.dot :]])
        return f"{self.production.lhs} -> {symbols} ({self.start})"


class EarleyParser:
    """The Earley parser of one grammar, reusable for any number of sequences.

    The grammar's integer-coded structure is :attr:`tables`, a :class:`ParserTables` built once;
    the parser owns the caches filled from it (prediction per nonterminal and lookahead, and the
    probabilistic prefix tables, built on the first prefix query).

    Args:
        grammar: the PCFG.
    """

    def __init__(self, grammar: Grammar) -> None:
        self.grammar = grammar
        self.tables = ParserTables.from_grammar(grammar)
        # token -> nonterminal -> first dotted rules predicted from the nonterminal that can scan
        # the token (depends on the tables only).
        self._predict_cache: dict[int, dict[int, tuple[int, ...]]] = {}
        self._prefix_tables: PrefixTables | None = None

    # -- helpers -----------------------------------------------------------------------------

    def encode(self, sequence: Sequence[str]) -> list[int]:
        """Terminal codes of a sequence.

        Raises:
            GrammarError: a symbol is not a terminal of the grammar (named, with its position).
        """
        table = self.tables.terminal_code
        try:
            return [table[s] for s in sequence]
        except KeyError:
            pass
        for position, symbol in enumerate(sequence):
            if symbol not in table:
                raise GrammarError(self.tables.not_a_terminal(symbol, position + 1)) from None
        raise AssertionError("unreachable")  # pragma: no cover

    def _predicted(self, nonterminal: int, token: int) -> tuple[int, ...]:
        """First dotted rules predicted (transitively) by ``nonterminal`` able to scan ``token``.

        A walk down the left corners that enters only nonterminals whose FIRST set holds the
        token (every rule that can scan it lies below such a path), so it costs what it finds,
        not the size of the left-corner closure. Sorted: the order of the productions.
        """
        tables = self.tables
        first = tables.first
        if token not in first[nonterminal]:
            return ()
        n_nt = tables.n_nonterminals
        productions_of = tables.productions_of
        production_rhs = tables.production_rhs
        first_rule = tables.production_first_rule
        rules = []
        seen = {nonterminal}
        frontier = [nonterminal]
        while frontier:
            for p in productions_of[frontier.pop()]:
                head = production_rhs[p][0]
                if head == token:
                    rules.append(first_rule[p])
                elif head < n_nt and token in first[head]:
                    rules.append(first_rule[p])
                    if head not in seen:
                        seen.add(head)
                        frontier.append(head)
        rules.sort()
        return tuple(rules)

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
        return pack_forest(self.tables, tuple(sequence), codes, chart)

    def chart(self, sequence: Sequence[str]) -> list[list[EarleyItem]]:
        """The non-predicted Earley items of each column, for inspection and debugging.

        Items are those the (lookahead-filtered) recogniser keeps; a column past a dead end is
        empty.
        """
        tables = self.tables
        codes = self.encode(sequence)
        columns: list[list[EarleyItem]] = [[] for _ in range(len(codes) + 1)]
        chart = self._recognize(codes, keep_dead_ends=True)
        if chart is None:  # pragma: no cover - keep_dead_ends always returns a chart
            return columns
        productions = self.grammar.productions
        for i, column in enumerate(chart.items):
            for key in column:
                start, rule = tables.split_item(key)
                production = productions[tables.rule_production[rule]]
                columns[i].append(EarleyItem(production, tables.rule_dot[rule], start))
        return columns

    def _recognize(self, codes: list[int], keep_dead_ends: bool = False) -> Chart | None:
        """Structural Earley recognition: the chart, or None when the sequence is not in the
        language (unless ``keep_dead_ends``)."""
        n = len(codes)
        tables = self.tables
        n_nt = tables.n_nonterminals
        rule_next = tables.rule_next
        item_rule = tables.item_rule
        item_key = tables.item_key
        completed = tables.completed
        split_constituent = tables.split_constituent
        first = tables.first
        predicted = self._predicted
        predict_cache = self._predict_cache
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
            for key in scan:  # scanning into this column: the dot moves over the token
                col_items[key + 1] = [i - 1]
                new_keys.append(key + 1)
            while True:
                for new in new_keys:
                    rule = item_rule(new)
                    symbol = rule_next[rule]
                    if symbol < 0:
                        ck = completed(new)
                        rules = col_cons.get(ck)
                        if rules is None:
                            col_cons[ck] = [rule]
                            worklist.append(ck)
                        else:
                            rules.append(rule)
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
                start, lhs = split_constituent(worklist.pop())  # complete lhs over start..i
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
            cache = predict_cache.get(token)
            if cache is None:
                cache = predict_cache[token] = {}
            rules_here: set[int] = set()
            for head in list(col_waits) if i > 0 else [0]:
                found = cache.get(head)
                if found is None:
                    found = cache[head] = predicted(head, token)
                rules_here.update(found)
            for rule in rules_here:
                symbol = rule_next[rule]
                if symbol < n_nt:
                    waiting = col_waits.get(symbol)
                    if waiting is None:
                        col_waits[symbol] = [item_key(i, rule)]
                    else:
                        waiting.append(item_key(i, rule))
                else:
                    next_scan.append(item_key(i, rule))
            if not next_scan and not keep_dead_ends:
                return None
            scan = next_scan
        if 0 not in constituents[n] and not keep_dead_ends:
            return None
        return Chart(items, constituents)

    # -- prefixes ----------------------------------------------------------------------------

    def _tables(self) -> PrefixTables:
        if self._prefix_tables is None:
            self._prefix_tables = PrefixTables(self.tables)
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

        0.0 for the empty prefix (the log termination probability for an inconsistent grammar:
        see :class:`grammar.prefix.PrefixTables`), -inf for a prefix no sentence starts with.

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
