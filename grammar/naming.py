"""Readable nonterminal names derived from what the nonterminals derive (paper Section V-A calls
this future work; the paper named its nonterminals by hand).

``readable`` names: primitive names are split into words at ``_`` (``place_left`` -> ``place``,
``left``). A nonterminal with one production is named after the distinct words of its shortest
terminal yield: all of them if there are at most ``max_words + 1``, else the first
``max_words - 1`` and the last (``close place_left open`` -> ``CLOSE_PLACE_LEFT_OPEN``,
``take_board close_board give_board open_board home`` -> ``TAKE_BOARD_HOME``).
A nonterminal with several productions is named after the first word its yields share, followed
by the first word of each production's yield that the others do not share, joined by ``OR``
(``pick_near TO | pick_far TO`` -> ``PICK_NEAR_OR_FAR``). Names are upper case, START stays
START, and clashes (with each other or with a terminal) get ``_2``, ``_3``, ... in the canonical
order of :class:`~grammar.structure.Structure` colours, so the names depend only on the structure,
never on the order in which a run created the nonterminals. ``index`` names: ``N1, N2, ...`` in
breadth-first order from START (productions in listed order).
"""

from __future__ import annotations

import re

from grammar.errors import GrammarError
from grammar.model import Grammar, Production
from grammar.rule_graph import reachable
from grammar.structure import Structure

_WORD = re.compile(r"[A-Za-z0-9]+")


def shortest_yields(grammar: Grammar) -> dict[str, tuple[str, ...]]:
    """A shortest terminal string each nonterminal derives (ties: the lexicographically least,
    so the result does not depend on the order of the productions)."""
    rules = grammar.rules()
    best: dict[str, tuple[str, ...]] = {}
    changed = True
    while changed:
        changed = False
        for lhs, productions in rules.items():
            for production in productions:
                if any(s in rules and s not in best for s in production.rhs):
                    continue
                candidate = tuple(
                    t for s in production.rhs for t in (best[s] if s in rules else (s,))
                )
                old = best.get(lhs)
                if old is None or (len(candidate), candidate) < (len(old), old):
                    best[lhs] = candidate
                    changed = True
    return best


def _words(symbols: tuple[str, ...]) -> list[str]:
    out: list[str] = []
    for symbol in symbols:
        for word in _WORD.findall(symbol):
            word = word.upper()
            if word not in out:
                out.append(word)
    return out


def _production_yield(
    production: Production, yields: dict[str, tuple[str, ...]], rules: set[str]
) -> tuple[str, ...]:
    return tuple(t for s in production.rhs for t in (yields[s] if s in rules else (s,)))


def readable_name(grammar: Grammar, nonterminal: str, max_words: int = 3) -> str:
    """The readable name of one nonterminal before clashes are resolved."""
    yields = shortest_yields(grammar)
    rules = set(grammar.nonterminals)
    productions = grammar.productions_of(nonterminal)
    if len(productions) == 1:
        words = _words(yields[nonterminal])
        if len(words) > max_words + 1:
            # The first words and the last: nested chunks that share a beginning stay apart.
            words = words[: max_words - 1] + words[-1:]
        return "_".join(words) or "RULE"
    word_lists = [
        _words(y) for y in sorted(_production_yield(p, yields, rules) for p in productions)
    ]
    shared = [w for w in word_lists[0] if all(w in other for other in word_lists[1:])]
    distinct: list[str] = []
    for words in word_lists:
        own = next((w for w in words if w not in shared and w not in distinct), None)
        if own is not None:
            distinct.append(own)
    head = shared[:1]
    tail = "_OR_".join(distinct[:max_words])
    return "_".join(head + ([tail] if tail else [])) or "RULE"


def name_nonterminals(grammar: Grammar, style: str = "readable", max_words: int = 3) -> Grammar:
    """The grammar with its nonterminals renamed (START kept).

    Args:
        grammar: any grammar.
        style: ``"readable"`` or ``"index"``.
        max_words: at most this many words from a single production's yield.

    Raises:
        GrammarError: an unknown style.
    """
    if style not in ("readable", "index"):
        raise GrammarError(f"unknown naming style {style!r} (readable or index)")
    others = [lhs for lhs in grammar.nonterminals if lhs != grammar.start]
    mapping = {grammar.start: grammar.start}
    if style == "index":
        rhss = {lhs: [p.rhs for p in prods] for lhs, prods in grammar.rules().items()}
        order = reachable(grammar.start, rhss)[1:]
        mapping.update({name: f"N{i}" for i, name in enumerate(order, start=1)})
    else:
        colors = Structure.from_grammar(grammar).colors
        taken = {grammar.start} | set(grammar.terminals)
        for name in sorted(others, key=lambda n: colors[n]):
            base = readable_name(grammar, name, max_words)
            candidate, suffix = base, 2
            while candidate in taken:
                candidate, suffix = f"{base}_{suffix}", suffix + 1
            taken.add(candidate)
            mapping[name] = candidate
    return Grammar(
        tuple(
            Production(mapping[p.lhs], tuple(mapping.get(s, s) for s in p.rhs), p.prob)
            for p in grammar.productions
        ),
        grammar.start,
    )
