"""``mpgrammar parse | next | sample | fit | draw``: the PCFG engine on the command line."""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from experiments.cli_checks import non_negative_float, non_negative_int, positive_int, seed
from grammar.consistency import InconsistentGrammarWarning, conditioned_on_termination
from grammar.demos import read_numbered_demos
from grammar.earley import EarleyParser, ImpossiblePrefixError
from grammar.errors import GrammarError
from grammar.inside_outside import inside_outside, parse_numbered_demos
from grammar.sampling import DEFAULT_MAX_LENGTH, sample
from grammar.text import format_grammar, read_grammar
from mpgrammar.limits import MAX_DEMO_LENGTH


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

    sampler = subparsers.add_parser(
        "sample", help="sample sequences from a grammar (one per line, as they are drawn)"
    )
    sampler.add_argument("grammar", help="grammar file (text format, or .json)")
    sampler.add_argument(
        "-n", type=non_negative_int, default=10, help="number of sequences (default 10)"
    )
    sampler.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    sampler.add_argument(
        "--max-length",
        type=positive_int,
        default=DEFAULT_MAX_LENGTH,
        help=f"error out when a sequence grows past this (default {DEFAULT_MAX_LENGTH})",
    )
    sampler.set_defaults(handler=sample_command)

    fit = subparsers.add_parser(
        "fit", help="re-estimate a grammar's probabilities by inside-outside on demonstrations"
    )
    fit.add_argument("grammar", help="grammar file (text format, or .json)")
    fit.add_argument("demos", help="DEMOS file: one demonstration per line")
    fit.add_argument(
        "--max-rounds", type=non_negative_int, default=100, help="EM rounds at most (100)"
    )
    fit.add_argument(
        "--tolerance", type=non_negative_float, default=1e-6, help="stop below this gain"
    )
    fit.set_defaults(handler=fit_command)

    draw = subparsers.add_parser(
        "draw", help="draw a sequence's Viterbi parse tree to an image (matplotlib)"
    )
    draw.add_argument("grammar", help="grammar file (text format, or .json)")
    draw.add_argument("--seq", required=True, help='the sequence, e.g. "pick_near close ..."')
    draw.add_argument(
        "--out", required=True, type=_image_path, help="the image: .png (or .svg, .pdf, ...)"
    )
    draw.set_defaults(handler=draw_command)


@contextmanager
def _warnings_as_lines(command: str) -> Iterator[None]:
    """The library's warnings about the grammar as one line each on stderr (no source lines)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InconsistentGrammarWarning)
        yield
    for warning in caught:
        if issubclass(warning.category, InconsistentGrammarWarning):
            print(f"mpgrammar {command}: warning: {warning.message}", file=sys.stderr)
        else:
            warnings.showwarning(
                warning.message, warning.category, warning.filename, warning.lineno
            )


def _image_path(text: str) -> str:
    """An ``--out`` path whose suffix matplotlib can write (checked before any work)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    kind = text.rsplit(".", 1)[-1].lower() if "." in text.rsplit("/", 1)[-1] else ""
    supported = FigureCanvasAgg.get_supported_filetypes()
    if kind not in supported:
        choices = ", ".join("." + k for k in sorted(supported))
        raise argparse.ArgumentTypeError(f"{text!r} is not an image file name ({choices})")
    return text


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _symbols(text: str, option: str, parser: EarleyParser) -> list[str]:
    symbols = text.split()
    MAX_DEMO_LENGTH.check(len(symbols), option, "sequence")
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
    positive = forest.positive_parse_count
    shown = "" if positive == forest.parse_count else f"  ({positive} of probability > 0)"
    print(f"parses:      {forest.parse_count}{shown}")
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
        with _warnings_as_lines("next"):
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
    """Print each sentence as it is drawn (the same stream as ``sample_many``)."""
    grammar = read_grammar(args.grammar)
    rng = np.random.default_rng(args.seed)
    with _warnings_as_lines("sample"):  # sample_many's conditioning, its warning once
        finite = conditioned_on_termination(grammar)
    for _ in range(args.n):
        print(" ".join(sample(finite, rng, args.max_length)))
    return 0


def fit_command(args: argparse.Namespace) -> int:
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


def draw_command(args: argparse.Namespace) -> int:
    from experiments.plots import plot_tree

    grammar = read_grammar(args.grammar)
    parser = EarleyParser(grammar)
    forest = parser.parse(_symbols(args.seq, "--seq", parser))
    best = forest.viterbi()
    shown = " ".join(forest.sequence) or "(empty)"
    if best is None:
        raise GrammarError(f"--seq: '{shown}' is not in the language of {args.grammar}")
    log_prob, tree = best
    if log_prob == -math.inf:
        raise GrammarError(
            f"--seq: '{shown}' has only parse trees of probability 0 under {args.grammar}"
        )
    parses = forest.positive_parse_count
    title = f"Viterbi tree, log p = {log_prob:.4g} ({parses} parse{'s' * (parses != 1)} of p > 0)"
    path = plot_tree(tree, args.out, title)
    print(f"{path}: {tree}")
    return 0
