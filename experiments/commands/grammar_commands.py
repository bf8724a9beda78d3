"""``mpgrammar parse | next | sample | fit``: the PCFG engine on the command line."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

from grammar.demos import read_numbered_demos
from grammar.earley import EarleyParser, ImpossiblePrefixError
from grammar.errors import GrammarError
from grammar.inside_outside import inside_outside, parse_numbered_demos
from grammar.sampling import DEFAULT_MAX_LENGTH, sample_many
from grammar.text import format_grammar, read_grammar


def register(subparsers: argparse._SubParsersAction) -> None:
    parse = subparsers.add_parser(
        "parse", help="parse a sequence: inside probability, parse count, Viterbi tree"
    )
    parse.add_argument("grammar", help="grammar file (text format, or .json)")
    parse.add_argument("--seq", required=True, help='the sequence, e.g. "pick_near close ..."')
    parse.add_argument("--json", action="store_true", help="print JSON")
    parse.set_defaults(handler=parse_command)

    nxt = subparsers.add_parser(
        "next", help="distribution of the next terminal (and of <end>) after a prefix"
    )
    nxt.add_argument("grammar", help="grammar file (text format, or .json)")
    nxt.add_argument("--prefix", required=True, help='the prefix, e.g. "pick_near" ("" allowed)')
    nxt.add_argument("--json", action="store_true", help="print JSON")
    nxt.set_defaults(handler=next_command)

    sample = subparsers.add_parser("sample", help="sample sequences from a grammar")
    sample.add_argument("grammar", help="grammar file (text format, or .json)")
    sample.add_argument("-n", type=int, default=10, help="number of sequences (default 10)")
    sample.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    sample.add_argument(
        "--max-length",
        type=int,
        default=DEFAULT_MAX_LENGTH,
        help=f"error out when a sequence grows past this (default {DEFAULT_MAX_LENGTH})",
    )
    sample.set_defaults(handler=sample_command)

    fit = subparsers.add_parser(
        "fit", help="re-estimate a grammar's probabilities by inside-outside on demonstrations"
    )
    fit.add_argument("grammar", help="grammar file (text format, or .json)")
    fit.add_argument("demos", help="DEMOS file: one demonstration per line")
    fit.add_argument("--max-rounds", type=int, default=100, help="EM rounds at most (100)")
    fit.add_argument("--tolerance", type=float, default=1e-6, help="stop below this gain")
    fit.set_defaults(handler=fit_command)


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _symbols(text: str, option: str, parser: EarleyParser) -> list[str]:
    symbols = text.split()
    try:
        parser.encode(symbols)
    except GrammarError as error:
        raise GrammarError(f"{option}: {error}") from None
    return symbols


def parse_command(args: argparse.Namespace) -> int:
    grammar = read_grammar(args.grammar)
    parser = EarleyParser(grammar)
    forest = parser.parse(_symbols(args.seq, "--seq", parser))
    best = forest.viterbi()
    if args.json:
        report: dict[str, Any] = {
            "log_inside": _finite(forest.log_inside),
            "log_average": _finite(forest.log_average),
            "parses": forest.parse_count,
            "viterbi": None
            if best is None
            else {"log_prob": _finite(best[0]), "tree": str(best[1])},
        }
        print(json.dumps(report))
        return 0
    print(f"sequence:    {len(forest.sequence)} symbols")
    print(f"parses:      {forest.parse_count}")
    if best is None:
        print(f"not in the language of {args.grammar}")
        return 0
    print(f"log inside:  {forest.log_inside:.6g}  (p = {math.exp(forest.log_inside):.6g})")
    print(f"log average: {forest.log_average:.6g}")
    print(f"viterbi:     {best[0]:.6g}  {best[1]}")
    return 0


def next_command(args: argparse.Namespace) -> int:
    grammar = read_grammar(args.grammar)
    parser = EarleyParser(grammar)
    prefix = _symbols(args.prefix, "--prefix", parser)
    try:
        distribution = parser.next_distribution(prefix)
    except ImpossiblePrefixError as error:
        print(f"mpgrammar next: {error}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps({"distribution": distribution}))
        return 0
    for name, prob in sorted(distribution.items(), key=lambda item: -item[1]):
        if prob > 0.0:
            print(f"{prob:.6f}  {name}")
    return 0


def sample_command(args: argparse.Namespace) -> int:
    if args.n < 0:
        raise GrammarError(f"-n must be >= 0, got {args.n}")
    grammar = read_grammar(args.grammar)
    rng = np.random.default_rng(args.seed)
    for sentence in sample_many(grammar, args.n, rng, args.max_length):
        print(" ".join(sentence))
    return 0


def fit_command(args: argparse.Namespace) -> int:
    if args.max_rounds < 0:
        raise GrammarError(f"--max-rounds must be >= 0, got {args.max_rounds}")
    if math.isnan(args.tolerance):
        raise GrammarError("--tolerance must be a number, got nan")
    grammar = read_grammar(args.grammar)
    numbered = read_numbered_demos(args.demos)
    forests = parse_numbered_demos(grammar, numbered, args.demos, args.grammar)
    try:
        result = inside_outside(
            grammar,
            [demo for _, demo in numbered],
            max_rounds=args.max_rounds,
            tolerance=args.tolerance,
            forests=forests,
        )
    except GrammarError as error:
        raise GrammarError(f"{args.demos}: {error}") from None
    sys.stdout.write(format_grammar(result.grammar))
    print(
        f"inside-outside: {result.rounds} rounds, log-likelihood "
        f"{result.history[0]:.6g} -> {result.log_likelihood:.6g}",
        file=sys.stderr,
    )
    return 0
