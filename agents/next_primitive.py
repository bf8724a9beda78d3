"""The grammar's next-primitive distribution over an env's Discrete action space.

Both the PCFG policy and the grammar mask ask the same question: given the primitives of the
current sentence, how probable is each primitive next, and how probable is it that the sentence
ends here? The Earley parser answers it over terminal names (``next_distribution(prefix)``); this
module maps the answer onto action indices (the env's ``primitive_names`` order) and caches it
per prefix, since episodes revisit the same prefixes over and over.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from agents.errors import AgentError
from agents.sequence_policy import SentenceModel
from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.model import Grammar

END = "<end>"


class NextPrimitiveModel(SentenceModel):
    """The grammar's distribution of the next primitive, indexed like the env's actions.

    Args:
        grammar: the PCFG; its terminals must all be names in ``primitive_names``.
        primitive_names: the env's primitives in action-index order.

    Raises:
        AgentError: a terminal of the grammar is not one of ``primitive_names``.
    """

    def __init__(self, grammar: Grammar, primitive_names: Sequence[str]) -> None:
        super().__init__(primitive_names)
        names = self.primitive_names
        unknown = [t for t in grammar.terminals if t not in names]
        if unknown:
            raise AgentError(
                f"grammar terminal {unknown[0]!r} is not a primitive of the env "
                f"(primitives: {', '.join(names)})"
            )
        self.grammar = grammar
        self._index = {name: i for i, name in enumerate(names)}
        self._parser = EarleyParser(grammar)
        self._cache: dict[tuple[int, ...], tuple[NDArray[np.float64], float]] = {}

    def distribution(self, sentence: Sequence[int]) -> tuple[NDArray[np.float64], float]:
        """The next primitive's probabilities and the probability that the sentence ends.

        Args:
            sentence: the action indices of the sentence so far.

        Returns:
            ``(next_probs, end_prob)``: ``next_probs`` is ``(n_actions,)``; together with
            ``end_prob`` it sums to 1, or everything is 0 when ``sentence`` is no prefix of
            the grammar's language.
        """
        key = tuple(int(a) for a in sentence)
        cached = self._cache.get(key)
        if cached is None:
            cached = self._compute(key)
            self._cache[key] = cached
        probs, end = cached
        return probs.copy(), end

    def _compute(self, key: tuple[int, ...]) -> tuple[NDArray[np.float64], float]:
        probs = np.zeros(self.n_actions)
        if any(not 0 <= a < self.n_actions for a in key):
            return probs, 0.0
        prefix = [self.primitive_names[a] for a in key]
        if any(name not in self.grammar.terminals for name in prefix):
            return probs, 0.0
        try:
            answer = self._parser.next_distribution(prefix)
        except GrammarError:
            return probs, 0.0  # the parser's way of saying "no such prefix"
        end = float(answer.get(END, 0.0))
        for symbol, prob in answer.items():
            if symbol != END:
                probs[self._index[symbol]] = float(prob)
        return probs, end
