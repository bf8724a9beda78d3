"""The initial grammar of the induction (paper Fig. 4a)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

from grammar.errors import GrammarError
from grammar.model import Grammar, Production

START = "START"


def initial_grammar(demos: Sequence[Sequence[str]], start: str = START) -> Grammar:
    """``START -> DEMO_i`` with the relative frequency of the i-th distinct demonstration (in
    order of first appearance) and ``DEMO_i -> d_i``.

    Raises:
        GrammarError: no demonstrations, an empty one, or a primitive named like a nonterminal.
    """
    counts = Counter(tuple(d) for d in demos)
    if not counts:
        raise GrammarError("no demonstrations to induce a grammar from")
    names = [f"DEMO{i}" for i in range(1, len(counts) + 1)]
    reserved = set(names) | {start}
    productions = []
    for name, (demo, count) in zip(names, counts.items(), strict=True):
        if not demo:
            raise GrammarError("an empty demonstration cannot be derived (no epsilon rules)")
        clash = reserved.intersection(demo)
        if clash:
            raise GrammarError(f"primitive {sorted(clash)[0]!r} clashes with a nonterminal name")
        productions.append(Production(start, (name,), count / len(demos)))
    productions += [Production(n, d, 1.0) for n, d in zip(names, counts, strict=True)]
    return Grammar(tuple(productions), start)
