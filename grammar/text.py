"""Grammar text format, JSON, and the paper's layout (Fig. 4).

The text format::

    # comment
    START -> MOVE [1.0]
    MOVE  -> pick_near TO [0.4] | pick_far TO [0.6]
          |  pick_any TO [0.0]

One rule per line; a line that begins with ``|`` continues the rule above it, and a left-hand
side may also appear on several lines. A symbol is a nonterminal iff it appears on a left-hand
side. The first rule's left-hand side is the start symbol. A production without ``[p]`` gets an
equal share of what the explicit probabilities of its nonterminal leave (with none given: the
uniform share). :func:`format_grammar` writes probabilities with ``repr`` so that
``parse_grammar(format_grammar(g)) == g`` exactly.

The readers accept only what they can write back (documented choices):

- a symbol is a run of printable characters without whitespace, ``[``, ``]``, ``|``, ``#`` or
  ``->``, and not ``<end>`` (the parser's end-of-sentence marker); the JSON reader checks its
  symbols by the same rule, so that every grammar it reads can be written in the text format;
- a production listed twice for one nonterminal (``START -> a [0.3] | a [0.7]``) is an error,
  not merged: the two would count as two parse trees of the same sentence;
- a UTF-8 byte-order mark at the start of the text is dropped;
- JSON fields must have their own types: ``rhs`` a list of symbols (not a string), ``prob`` a
  number (not ``true`` nor ``"1"``), no unknown keys;
- a grammar of more than ``MPGRAMMAR_MAX_GRAMMAR_SYMBOLS`` right-hand-side symbols is refused
  while it is read (:mod:`mpgrammar.limits`), and the file size and JSON depth are limited too.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from grammar.errors import GrammarError
from grammar.files import BYTE_ORDER_MARK, read_text_file, write_text_file
from grammar.model import Grammar, Production
from mpgrammar.files import parse_json
from mpgrammar.limits import MAX_GRAMMAR_SYMBOLS

_PROBABILITY = re.compile(r"\[\s*([^\]]*?)\s*\]\s*$")
_SYMBOL = re.compile(r"^[^\s\[\]|#]+$")
END_MARKER = "<end>"


def symbol_problem(symbol: object) -> str | None:
    """Why ``symbol`` cannot be a symbol of the text format, or None when it can."""
    if not isinstance(symbol, str):
        return f"{symbol!r} is not a string"
    if not symbol or not _SYMBOL.match(symbol) or "->" in symbol or not symbol.isprintable():
        return (
            f"bad symbol {symbol!r} (a symbol is printable, without whitespace, '[', ']', '|', "
            "'#' or '->')"
        )
    if symbol == END_MARKER:
        return f"bad symbol {symbol!r} (reserved for the end of a sentence)"
    return None


class _SymbolCount:
    """Counts right-hand-side symbols while a grammar is read, against the grammar-size limit."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.limit = MAX_GRAMMAR_SYMBOLS.value
        self.total = 0

    def add(self, count: int) -> None:
        self.total += count
        if self.total > self.limit:
            MAX_GRAMMAR_SYMBOLS.check(self.total, self.source, "grammar", at_least=True)


def parse_grammar(text: str, source: str = "<grammar>") -> Grammar:
    """Read a grammar from the text format.

    Args:
        text: the grammar text.
        source: a name for messages, usually the file's path.

    Raises:
        GrammarError: ``source:line: problem`` for the first problem found.
    """
    entries: list[tuple[str, tuple[str, ...], float | None, int]] = []
    first_line: dict[str, int] = {}
    listed: dict[tuple[str, tuple[str, ...]], int] = {}
    count = _SymbolCount(source)
    current: str | None = None
    for number, raw in enumerate(text.removeprefix(BYTE_ORDER_MARK).splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("|"):
            if current is None:
                raise GrammarError(f"{source}:{number}: '|' continues no rule")
            body = line[1:]
        else:
            if "->" not in line:
                raise GrammarError(f"{source}:{number}: expected 'LHS -> production', got {line!r}")
            head, body = line.split("->", 1)
            current = head.strip()
            if symbol_problem(current) is not None:
                raise GrammarError(f"{source}:{number}: bad left-hand side {current!r}")
            first_line.setdefault(current, number)
        for alternative in body.split("|"):
            entry = (current, *_parse_alternative(alternative, source, number, current))
            count.add(len(entry[1]))
            key = (current, entry[1])
            if key in listed:
                raise GrammarError(
                    f"{source}:{number}: rule {current}: production {' '.join(entry[1])} is "
                    f"listed twice (first on line {listed[key]})",
                    rule=current,
                )
            listed[key] = number
            entries.append(entry)

    if not entries:
        raise GrammarError(f"{source}: no rules")
    productions = _resolve_probabilities(entries, source)
    try:
        return Grammar(tuple(productions))
    except GrammarError as error:
        line_number = first_line.get(error.rule or "")
        where = f"{source}:{line_number}" if line_number else source
        raise GrammarError(f"{where}: {error}", rule=error.rule) from None


def _parse_alternative(
    alternative: str, source: str, number: int, lhs: str
) -> tuple[tuple[str, ...], float | None, int]:
    alternative = alternative.strip()
    probability: float | None = None
    match = _PROBABILITY.search(alternative)
    if match:
        try:
            probability = float(match.group(1))
        except ValueError:
            raise GrammarError(
                f"{source}:{number}: rule {lhs}: probability {match.group(1)!r} is not a number"
            ) from None
        if not math.isfinite(probability) or not 0.0 <= probability <= 1.0:
            raise GrammarError(
                f"{source}:{number}: rule {lhs}: probability {probability!r} is outside [0, 1]"
            )
        alternative = alternative[: match.start()].strip()
    symbols = tuple(alternative.split())
    if not symbols:
        raise GrammarError(f"{source}:{number}: rule {lhs}: empty production")
    for symbol in symbols:
        problem = symbol_problem(symbol)
        if problem is not None:
            raise GrammarError(f"{source}:{number}: rule {lhs}: {problem}")
    return symbols, probability, number


def _resolve_probabilities(
    entries: list[tuple[str, tuple[str, ...], float | None, int]], source: str
) -> list[Production]:
    explicit: dict[str, float] = {}
    missing: dict[str, int] = {}
    for lhs, _, probability, _ in entries:
        if probability is None:
            missing[lhs] = missing.get(lhs, 0) + 1
        else:
            explicit[lhs] = explicit.get(lhs, 0.0) + probability
    productions = []
    for lhs, rhs, probability, number in entries:
        if probability is None:
            rest = 1.0 - explicit.get(lhs, 0.0)
            if rest < -1e-6:
                raise GrammarError(
                    f"{source}:{number}: rule {lhs}: explicit probabilities already exceed 1"
                )
            probability = max(rest, 0.0) / missing[lhs]
        productions.append(Production(lhs, rhs, probability))
    return productions


def format_grammar(grammar: Grammar) -> str:
    """The grammar in the text format, one line per nonterminal, exact probabilities (the
    grammar's ``str``, which :func:`parse_grammar` reads back)."""
    return str(grammar)


def pretty(grammar: Grammar, digits: int = 2) -> str:
    """The grammar in the paper's layout (Fig. 4): aligned arrows, one production per line."""
    width = max(len(lhs) for lhs in grammar.nonterminals)
    lines = []
    for lhs, productions in grammar.rules().items():
        for index, p in enumerate(productions):
            head = f"{lhs:<{width}} \u2192" if index == 0 else " " * (width + 2)
            lines.append(f"{head} {' '.join(p.rhs)} ({p.prob:.{digits}f})")
    return "\n".join(lines) + "\n"


def grammar_to_json(grammar: Grammar) -> dict[str, Any]:
    """A JSON-ready dict: ``{"start": S, "rules": [{"lhs", "productions": [{"rhs", "prob"}]}]}``."""
    return {
        "start": grammar.start,
        "rules": [
            {"lhs": lhs, "productions": [{"rhs": list(p.rhs), "prob": p.prob} for p in prods]}
            for lhs, prods in grammar.rules().items()
        ],
    }


def grammar_from_json(data: Any, source: str = "<json>") -> Grammar:
    """Inverse of :func:`grammar_to_json`, strict about the types of the fields.

    Raises:
        GrammarError: ``source: rules[0].productions[1].rhs: expected a list of symbols, got
            'abc'``, a symbol the text format cannot write, a production listed twice, or an
            invalid grammar.
        LimitError: more than ``MPGRAMMAR_MAX_GRAMMAR_SYMBOLS`` right-hand-side symbols.
    """
    top = _fields(data, "", {"start", "rules"}, {"start", "rules"}, source)
    rules = _typed(top["rules"], list, "rules", "a list of rules", source)
    count = _SymbolCount(source)
    productions: list[Production] = []
    listed: set[tuple[str, tuple[str, ...]]] = set()
    for i, rule in enumerate(rules):
        where = f"rules[{i}]"
        fields = _fields(rule, where, {"lhs", "productions"}, {"lhs", "productions"}, source)
        lhs = _symbol(fields["lhs"], f"{where}.lhs", source)
        alternatives = _typed(
            fields["productions"], list, f"{where}.productions", "a list of productions", source
        )
        for j, production in enumerate(alternatives):
            at = f"{where}.productions[{j}]"
            entry = _fields(production, at, {"rhs", "prob"}, {"rhs", "prob"}, source)
            rhs_list = _typed(entry["rhs"], list, f"{at}.rhs", "a list of symbols", source)
            count.add(len(rhs_list))
            rhs = tuple(_symbol(s, f"{at}.rhs[{k}]", source) for k, s in enumerate(rhs_list))
            prob = entry["prob"]
            if isinstance(prob, bool) or not isinstance(prob, int | float):
                raise GrammarError(f"{source}: {at}.prob: expected a number, got {prob!r}")
            if (lhs, rhs) in listed:
                raise GrammarError(
                    f"{source}: {at}: rule {lhs}: production {' '.join(rhs)} is listed twice",
                    rule=lhs,
                )
            listed.add((lhs, rhs))
            try:
                productions.append(Production(lhs, rhs, float(prob)))
            except (GrammarError, OverflowError) as error:
                raise GrammarError(f"{source}: {at}: {error}", rule=lhs) from None
    start = _symbol(top["start"], "start", source)
    try:
        return Grammar(tuple(productions), start)
    except GrammarError as error:
        raise GrammarError(f"{source}: {error}", rule=error.rule) from None


def _typed(value: Any, kind: type, where: str, expected: str, source: str) -> Any:
    if not isinstance(value, kind):
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
        raise GrammarError(f"{source}: {where}: expected {expected}, got {shown}")
    return value


def _fields(
    value: Any, where: str, allowed: set[str], required: set[str], source: str
) -> dict[str, Any]:
    mapping = _typed(value, dict, where or "top level", "an object", source)
    unknown = sorted(set(mapping) - allowed)
    if unknown:
        raise GrammarError(f"{source}: {where or 'top level'}: unknown key {unknown[0]!r}")
    missing = sorted(required - set(mapping))
    if missing:
        raise GrammarError(f"{source}: {where or 'top level'}: missing key {missing[0]!r}")
    return mapping


def _symbol(value: Any, where: str, source: str) -> str:
    problem = symbol_problem(value)
    if problem is not None:
        raise GrammarError(f"{source}: {where}: {problem}")
    return str(value)


def read_grammar(path: str | Path) -> Grammar:
    """Read a grammar file: JSON when it ends in ``.json``, else the text format.

    Raises:
        GrammarError: the file is missing, unreadable or not a valid grammar.
    """
    path = Path(path)
    text = read_text_file(path, "grammar")
    if path.suffix == ".json":
        return grammar_from_json(parse_json(text, str(path), GrammarError), str(path))
    return parse_grammar(text, str(path))


def grammar_file_text(grammar: Grammar, path: str | Path) -> str:
    """The contents of a grammar file at ``path``: JSON when it ends in ``.json``, else the text
    format (what :func:`read_grammar` reads back)."""
    if Path(path).suffix == ".json":
        return json.dumps(grammar_to_json(grammar), indent=2) + "\n"
    return format_grammar(grammar)


def write_grammar(grammar: Grammar, path: str | Path) -> None:
    """Write a grammar file atomically: JSON when the path ends in ``.json``, else the text format.

    Raises:
        GrammarError: the file cannot be written (the message names it); the old file, if any,
            is left as it was.
    """
    write_text_file(path, grammar_file_text(grammar, path), "grammar")
