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
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from grammar.errors import GrammarError
from grammar.files import read_text_file
from grammar.model import Grammar, Production

_PROBABILITY = re.compile(r"\[\s*([^\]]*?)\s*\]\s*$")
_SYMBOL = re.compile(r"^[^\s\[\]|#]+$")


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
    current: str | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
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
            if not _SYMBOL.match(current):
                raise GrammarError(f"{source}:{number}: bad left-hand side {current!r}")
            first_line.setdefault(current, number)
        for alternative in body.split("|"):
            entries.append((current, *_parse_alternative(alternative, source, number, current)))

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
        if not _SYMBOL.match(symbol):
            raise GrammarError(f"{source}:{number}: rule {lhs}: bad symbol {symbol!r}")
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


def grammar_from_json(data: dict[str, Any], source: str = "<json>") -> Grammar:
    """Inverse of :func:`grammar_to_json`.

    Raises:
        GrammarError: the data is not of that shape or the grammar is invalid.
    """
    try:
        productions = tuple(
            Production(str(rule["lhs"]), tuple(str(s) for s in p["rhs"]), float(p["prob"]))
            for rule in data["rules"]
            for p in rule["productions"]
        )
        start = str(data["start"])
    except (KeyError, TypeError, ValueError) as error:
        if isinstance(error, GrammarError):
            raise GrammarError(f"{source}: {error}", rule=error.rule) from None
        raise GrammarError(f"{source}: not a grammar in JSON form ({error!r})") from None
    try:
        return Grammar(productions, start)
    except GrammarError as error:
        raise GrammarError(f"{source}: {error}", rule=error.rule) from None


def read_grammar(path: str | Path) -> Grammar:
    """Read a grammar file: JSON when it ends in ``.json``, else the text format.

    Raises:
        GrammarError: the file is missing, unreadable or not a valid grammar.
    """
    path = Path(path)
    text = read_text_file(path, "grammar")
    if path.suffix == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise GrammarError(f"{path}:{error.lineno}: invalid JSON ({error.msg})") from None
        return grammar_from_json(data, str(path))
    return parse_grammar(text, str(path))


def grammar_file_text(grammar: Grammar, path: str | Path) -> str:
    """The contents of a grammar file at ``path``: JSON when it ends in ``.json``, else the text
    format (what :func:`read_grammar` reads back)."""
    if Path(path).suffix == ".json":
        return json.dumps(grammar_to_json(grammar), indent=2) + "\n"
    return format_grammar(grammar)


def write_grammar(grammar: Grammar, path: str | Path) -> None:
    """Write a grammar file: JSON when the path ends in ``.json``, else the text format."""
    Path(path).write_text(grammar_file_text(grammar, path), encoding="utf-8")
