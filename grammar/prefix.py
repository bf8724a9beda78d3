"""Prefix probabilities and next-terminal distributions (Stolcke 1995, Jelinek-Lafferty 1991).

Stolcke's probabilistic Earley recursion in log space. Every Earley item carries a forward
probability ``alpha`` (the total probability of the partial leftmost derivations that produced
the prefix and end in the item) and an inner probability ``gamma`` (that of the item's
recognised part, rule probability included). Prediction uses the closure of the probabilistic
left-corner relation ``R_L = (I - P_L)^-1``, which sums over left recursion (applied sparsely:
:mod:`grammar.left_corner`). Completion needs no unit closure ``R_U``: unit cycles are
forbidden, so completing constituents by decreasing start and, within one start, in the tables'
unit-production order (``B`` before ``A`` when ``A -> B``) sees every constituent's inner
probability final before it is used.

Then for a prefix ``w`` of length ``i``: P(w...) is the sum of ``alpha`` over the items that
scanned ``w[i-1]``; P(w a ...) the sum of ``alpha`` over the items of column ``i`` that expect
terminal ``a``; and P(sentence == w) the inner probability of the start symbol over ``0..i``.
Items of probability 0 are dropped, so "impossible" means "probability 0".
"""

from __future__ import annotations

import heapq
import math

from grammar.consistency import conditioned_on_termination, termination_probabilities
from grammar.errors import GrammarError
from grammar.left_corner import LeftCornerClosure
from grammar.tables import ParserTables

END = "<end>"
_NEG_INF = -math.inf


class ImpossiblePrefixError(GrammarError):
    """No sentence of the language (with probability > 0) starts with the given prefix."""


def _log_add(a: float, b: float) -> float:
    if a < b:
        a, b = b, a
    if b == _NEG_INF:
        return a
    return a + math.log1p(math.exp(b - a))


def _log_sum(values: list[float]) -> float:
    top = max(values)
    if top == _NEG_INF:
        return top
    return top + math.log(sum([math.exp(x - top) for x in values]))


class PrefixTables:
    """Per-grammar probabilistic tables for :class:`PrefixState` (built lazily by the parser).

    An inconsistent grammar (finite sentences carry probability ``q < 1``, see
    :mod:`grammar.consistency`) is run conditioned on termination, with an
    :class:`~grammar.consistency.InconsistentGrammarWarning`: Stolcke's recursion on the
    grammar itself would count infinite derivations in every prefix probability. Reported log
    probabilities add ``log q`` back, so they stay probabilities of finite sentences of the
    grammar as given (the empty prefix: ``log q``; a whole sentence: its inside probability).

    Args:
        structure: the grammar's parser tables (its integer coding).

    Raises:
        GrammarError: no finite sentence has probability > 0, for example because the
            left-corner relation has a probability-1 cycle (prefix probabilities are then
            undefined).
    """

    def __init__(self, structure: ParserTables) -> None:
        self.structure = structure
        grammar = structure.grammar
        termination = termination_probabilities(grammar)
        try:
            conditioned = conditioned_on_termination(grammar, termination)
        except GrammarError:
            # Say "left-corner cycle" when that is why (it raises), else the general reason.
            LeftCornerClosure(structure, [p.prob for p in grammar.productions])
            raise
        #: log of the start symbol's termination probability (0.0 for a consistent grammar).
        self.log_termination = math.log(termination[grammar.start])
        productions = conditioned.productions
        log_probs = [p.log_prob for p in productions]
        self.left_corner_closure = LeftCornerClosure(structure, [p.prob for p in productions])
        # Productions of probability > 0 per nonterminal: (first dotted rule, log prob).
        self.predict: list[list[tuple[int, float]]] = [
            [
                (structure.production_first_rule[p], log_probs[p])
                for p in prods
                if log_probs[p] > _NEG_INF
            ]
            for prods in structure.productions_of
        ]


class _Column:
    """One Earley column: items ``start * D + dotted_rule`` -> [log alpha, log gamma]."""

    __slots__ = ("items", "waits", "scans", "log_prefix", "log_sentence")

    def __init__(self) -> None:
        self.items: dict[int, list[float]] = {}
        self.waits: dict[int, list[int]] = {}  # nonterminal -> keys of items expecting it
        self.scans: dict[int, list[int]] = {}  # terminal -> keys of items expecting it
        self.log_prefix = 0.0
        self.log_sentence = _NEG_INF


class PrefixState:
    """The probabilistic Earley chart after a prefix; immutable, extended one terminal at a time.

    Use :meth:`grammar.earley.EarleyParser.prefix_state`. ``extend`` returns a new state that
    shares the earlier columns, so a policy can keep one state per step and branch freely.
    """

    __slots__ = ("tables", "prefix", "_columns")

    def __init__(
        self, tables: PrefixTables, prefix: tuple[str, ...], columns: tuple[_Column, ...]
    ) -> None:
        self.tables = tables
        self.prefix = prefix
        self._columns = columns

    @classmethod
    def initial(cls, tables: PrefixTables) -> PrefixState:
        """The state of the empty prefix."""
        column = _Column()
        _predict(tables, column, 0, {0: 0.0})  # the dummy item  -> . START
        return cls(tables, (), (column,))

    @property
    def log_prefix_probability(self) -> float:
        """log P(some finite sentence starts with the prefix); for the empty prefix 0.0, or the
        log termination probability of an inconsistent grammar."""
        return self._columns[-1].log_prefix + self.tables.log_termination

    def extend(self, symbol: str) -> PrefixState:
        """The state after one more terminal.

        Raises:
            GrammarError: ``symbol`` is not a terminal of the grammar.
        """
        structure = self.tables.structure
        code = structure.terminal_code.get(symbol)
        if code is None:
            raise GrammarError(structure.not_a_terminal(symbol, len(self.prefix) + 1))
        column = _extend(self.tables, self._columns, code)
        return PrefixState(self.tables, (*self.prefix, symbol), (*self._columns, column))

    def log_next(self) -> dict[str, float]:
        """Unnormalised log P(prefix, next = a) per terminal and log P(sentence == prefix), under
        the grammar conditioned on termination (so up to the constant ``log_termination``)."""
        column = self._columns[-1]
        out = {}
        for name, code in self.tables.structure.terminal_code.items():
            keys = column.scans.get(code)
            out[name] = _log_sum([column.items[k][0] for k in keys]) if keys else _NEG_INF
        out[END] = column.log_sentence
        return out

    def next_distribution(self) -> dict[str, float]:
        """P(next = terminal | prefix) for every terminal and ``"<end>"``, summing to 1.

        Exact: the conditional given that the sentence is finite (for a consistent PCFG, the
        plain conditional).

        Raises:
            ImpossiblePrefixError: no sentence of probability > 0 starts with the prefix.
        """
        logs = self.log_next()
        total = _log_sum(list(logs.values()))
        if total == _NEG_INF:
            shown = " ".join(self.prefix) if self.prefix else "(empty)"
            raise ImpossiblePrefixError(f"no sentence of the language starts with '{shown}'")
        return {name: math.exp(value - total) for name, value in logs.items()}

    def __repr__(self) -> str:
        return f"PrefixState({' '.join(self.prefix)!r}, log_prefix={self.log_prefix_probability})"


def _predict(
    tables: PrefixTables, column: _Column, position: int, forward: dict[int, float]
) -> None:
    """Add the predicted items of ``column`` given per-nonterminal forward sums (log)."""
    structure = tables.structure
    n_nt = structure.n_nonterminals
    rule_next = structure.rule_next
    item_key = structure.item_key
    items, waits, scans = column.items, column.waits, column.scans
    predicted = tables.left_corner_closure.apply(forward)
    for y in sorted(predicted):
        alpha_y = predicted[y]
        for rule, log_prob in tables.predict[y]:
            key = item_key(position, rule)
            items[key] = [alpha_y + log_prob, log_prob]
            symbol = rule_next[rule]
            table = waits if symbol < n_nt else scans
            keys = table.get(symbol)
            if keys is None:
                table[symbol] = [key]
            else:
                keys.append(key)


def _extend(tables: PrefixTables, columns: tuple[_Column, ...], token: int) -> _Column:
    """Scan ``token`` from the last column, complete, predict: the next column."""
    structure = tables.structure
    n_nt = structure.n_nonterminals
    rule_next, rule_lhs = structure.rule_next, structure.rule_lhs
    split_item = structure.split_item
    rank = structure.unit_depth
    previous = columns[-1]
    position = len(columns)
    column = _Column()
    items, waits, scans = column.items, column.waits, column.scans
    gammas: dict[int, dict[int, float]] = {}  # start -> lhs -> log inner prob of constituent
    ranks: dict[int, list[tuple[int, int]]] = {}
    starts: list[int] = []  # max-heap (negated) of starts with pending constituents

    def add(key: int, alpha: float, gamma: float) -> None:
        start, rule = split_item(key)
        symbol = rule_next[rule]
        if symbol < 0:
            lhs = rule_lhs[rule]
            bucket = gammas.get(start)
            if bucket is None:
                gammas[start] = {lhs: gamma}
                ranks[start] = [(rank[lhs], lhs)]
                heapq.heappush(starts, -start)
            elif lhs in bucket:
                bucket[lhs] = _log_add(bucket[lhs], gamma)
            else:
                bucket[lhs] = gamma
                heapq.heappush(ranks[start], (rank[lhs], lhs))
            return
        entry = items.get(key)
        if entry is not None:
            entry[0] = _log_add(entry[0], alpha)
            entry[1] = _log_add(entry[1], gamma)
            return
        items[key] = [alpha, gamma]
        table = waits if symbol < n_nt else scans
        keys = table.get(symbol)
        if keys is None:
            table[symbol] = [key]
        else:
            keys.append(key)

    scanned = previous.scans.get(token, ())
    if not scanned:
        column.log_prefix = _NEG_INF
        return column
    alphas = []
    for key in scanned:
        alpha, gamma = previous.items[key]
        alphas.append(alpha)
        add(key + 1, alpha, gamma)
    column.log_prefix = _log_sum(alphas)

    while starts:
        start = -heapq.heappop(starts)
        bucket = gammas[start]
        pending = ranks[start]
        origin = columns[start]
        while pending:
            _, lhs = heapq.heappop(pending)
            inner = bucket[lhs]
            if start == 0 and lhs == 0:
                column.log_sentence = inner
            for key in origin.waits.get(lhs, ()):
                alpha, gamma = origin.items[key]
                add(key + 1, alpha + inner, gamma + inner)

    forward = {symbol: _log_sum([items[k][0] for k in keys]) for symbol, keys in waits.items()}
    _predict(tables, column, position, forward)
    return column
