"""The finite language of a PCFG: every sentence with its probability, exactly.

For a grammar without recursion every derivation is finite, and so is the language. Its
sentences and their probabilities are built bottom-up over the nonterminals, children first:
the strings a nonterminal derives are, per production, the concatenations of its symbols'
strings, with the product of their probabilities; two derivations of one string add up. The
probability of a sentence is therefore its inside probability, the sum over all its parse trees,
also when the grammar is ambiguous.

Conventions (documented choices):

- Productions of probability 0 are no derivations of the PCFG (as in the paper's average
  likelihood, :mod:`grammar.forest`): they are left out, so recursion only through them leaves
  the language finite, and a sentence they alone derive is not in it.
- A grammar whose start symbol reaches recursion through productions of probability > 0 has an
  infinite language (no unit cycles, no empty productions: each turn of the recursion adds a
  terminal), and :func:`finite_language` refuses it.
- The probabilities sum to the start symbol's termination probability: 1 for every grammar
  without recursion. (A grammar recursive only through nonterminals that never terminate, such
  as ``A -> A b [1.0] | c [0.0]``, puts the rest on infinite derivations.)
- The size is checked while the language is built: the strings a reachable nonterminal (or a
  prefix of one of its productions) derives each extend to distinct sentences, so no table ever
  holds more than ``max_sentences`` entries before the limit is reported.
"""

from __future__ import annotations

from collections.abc import Mapping

from grammar.errors import GrammarError
from grammar.model import Grammar
from grammar.rule_graph import productive, reachable, strongly_connected_components

#: The default bound on the number of sentences :func:`finite_language` builds.
DEFAULT_MAX_SENTENCES = 100_000

Sentence = tuple[str, ...]


def finite_language(
    grammar: Grammar, max_sentences: int = DEFAULT_MAX_SENTENCES
) -> dict[Sentence, float]:
    """Every sentence of the grammar's language with its probability (inside probability).

    Args:
        grammar: the PCFG.
        max_sentences: the most sentences to build; a larger language is refused.

    Returns:
        sentence -> its probability (the sum over its derivations), for every sentence of
        probability > 0, in the order the bottom-up construction meets them.

    Raises:
        GrammarError: the language is infinite (the message names the recursive nonterminals),
            larger than ``max_sentences``, or empty (no derivation of probability > 0
            terminates).
        ValueError: ``max_sentences`` < 1.
    """
    if max_sentences < 1:
        raise ValueError(f"max_sentences must be >= 1, got {max_sentences}")
    rules = _positive_rules(grammar)
    if grammar.start not in rules:
        raise GrammarError(
            f"the start symbol {grammar.start} derives no finite sentence of probability > 0"
        )
    strings: dict[str, dict[Sentence, float]] = {}
    for nonterminal in _children_first(grammar.start, rules):
        table: dict[Sentence, float] = {}
        for rhs, prob in rules[nonterminal]:
            partial: dict[Sentence, float] = {(): prob}
            for symbol in rhs:
                partial = _extend(partial, strings.get(symbol, {(symbol,): 1.0}))
                _check_size(partial, nonterminal, max_sentences)
            for string, value in partial.items():
                table[string] = table.get(string, 0.0) + value
            _check_size(table, nonterminal, max_sentences)
        strings[nonterminal] = table
    return strings[grammar.start]


def _positive_rules(grammar: Grammar) -> dict[str, list[tuple[Sentence, float]]]:
    """The productions of probability > 0 whose nonterminals all derive a terminal string
    through such productions, keyed by nonterminal (nonterminals with none left out)."""
    positive = {
        lhs: [p.rhs for p in productions if p.prob > 0.0]
        for lhs, productions in grammar.rules().items()
    }
    alive = productive(positive)
    rules: dict[str, list[tuple[Sentence, float]]] = {}
    for lhs in alive:
        usable = [
            (p.rhs, p.prob)
            for p in grammar.productions_of(lhs)
            if p.prob > 0.0 and all(s in alive or s not in positive for s in p.rhs)
        ]
        rules[lhs] = usable
    return rules


def _children_first(start: str, rules: Mapping[str, list[tuple[Sentence, float]]]) -> list[str]:
    """The nonterminals reachable from ``start``, each after every nonterminal it uses.

    Raises:
        GrammarError: a reachable nonterminal is recursive.
    """
    order = reachable(start, {lhs: [rhs for rhs, _ in rules[lhs]] for lhs in rules})
    code = {symbol: index for index, symbol in enumerate(order)}
    successors = [
        sorted({code[s] for rhs, _ in rules[lhs] for s in rhs if s in code}) for lhs in order
    ]
    components = strongly_connected_components(successors)
    for component in components:
        if len(component) > 1 or component[0] in successors[component[0]]:
            names = ", ".join(sorted(order[z] for z in component))
            raise GrammarError(
                f"the language is infinite: {start} reaches recursion through {names} "
                "(productions of probability > 0)",
                rule=order[min(component)],
            )
    return [order[component[0]] for component in components]


def _extend(
    partial: Mapping[Sentence, float], strings: Mapping[Sentence, float]
) -> dict[Sentence, float]:
    """Every concatenation of a string of ``partial`` with one of ``strings``, probabilities
    multiplied; concatenations that coincide add up."""
    out: dict[Sentence, float] = {}
    for head, head_prob in partial.items():
        for tail, tail_prob in strings.items():
            string = head + tail
            out[string] = out.get(string, 0.0) + head_prob * tail_prob
    return out


def _check_size(table: Mapping[Sentence, float], nonterminal: str, max_sentences: int) -> None:
    if len(table) > max_sentences:
        raise GrammarError(
            f"the language has more than {max_sentences} sentences ({nonterminal} alone derives "
            f"more than {max_sentences} strings); raise max_sentences to enumerate it",
            rule=nonterminal,
        )
