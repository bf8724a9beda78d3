"""Sampling sentences from a PCFG."""

from __future__ import annotations

import numpy as np

from grammar.consistency import conditioned_on_termination
from grammar.errors import GrammarError
from grammar.model import Grammar

DEFAULT_MAX_LENGTH = 10_000


def sample(
    grammar: Grammar, rng: np.random.Generator, max_length: int = DEFAULT_MAX_LENGTH
) -> tuple[str, ...]:
    """One sentence drawn from the grammar by leftmost expansion.

    On an inconsistent grammar a draw runs into ``max_length`` with the probability of an
    infinite derivation; :func:`sample_many` conditions on termination instead.

    Args:
        grammar: the PCFG.
        rng: the source of randomness.
        max_length: the guard: a derivation whose pending symbols exceed this raises instead of
            running away on a grammar that derives unboundedly long strings.

    Raises:
        GrammarError: the derivation grew past ``max_length`` symbols.
    """
    rules = grammar.rules()
    cumulative = {
        lhs: np.cumsum([p.prob for p in productions]) for lhs, productions in rules.items()
    }
    sentence: list[str] = []
    stack = [grammar.start]  # symbols still to expand, the next one last
    while stack:
        symbol = stack.pop()
        if symbol not in rules:
            sentence.append(symbol)
            continue
        weights = cumulative[symbol]
        index = int(np.searchsorted(weights, rng.random() * weights[-1], side="right"))
        rhs = rules[symbol][min(index, len(weights) - 1)].rhs
        stack.extend(reversed(rhs))
        if len(sentence) + len(stack) > max_length:
            raise GrammarError(
                f"sampling exceeded {max_length} symbols: the grammar derives very long "
                "strings with high probability (raise max_length if that is intended)"
            )
    return tuple(sentence)


def sample_many(
    grammar: Grammar, n: int, rng: np.random.Generator, max_length: int = DEFAULT_MAX_LENGTH
) -> list[tuple[str, ...]]:
    """``n`` sentences from :func:`sample`, conditioned on termination.

    An inconsistent grammar (see :mod:`grammar.consistency`) is sampled through its
    conditioned grammar, with an :class:`~grammar.consistency.InconsistentGrammarWarning`:
    the sentences have the grammar's distribution over finite sentences, and no draw runs away
    (a consistent grammar is sampled as it is, draw for draw as :func:`sample`).

    Raises:
        GrammarError: a derivation grew past ``max_length`` symbols, or no finite sentence has
            probability > 0.
    """
    finite = conditioned_on_termination(grammar)
    return [sample(finite, rng, max_length) for _ in range(n)]
