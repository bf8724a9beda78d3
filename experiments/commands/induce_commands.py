"""``mpgrammar induce | score | reproduce``: grammar induction on the command line."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from experiments.cli_checks import non_negative_int, positive_int, seed


def _add_prior_options(parser: argparse.ArgumentParser) -> None:
    from grammar.priors import PRIORS

    parser.add_argument("--prior", default="grammar-poisson", choices=list(PRIORS))
    parser.add_argument("--eta-rules", type=float, default=5.0, help="eta_calR (default 5)")
    parser.add_argument("--eta-productions", type=float, default=2.0, help="eta_R (default 2)")
    parser.add_argument("--eta-length", type=float, default=3.0, help="eta_r (default 3)")
    parser.add_argument(
        "--likelihood",
        choices=["average", "inside"],
        default="average",
        help="the paper's average over parse trees (default) or the plain inside probability",
    )


def _add_domain_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--domains",
        choices=["reversible", "paper"],
        default="reversible",
        help="operator domains: the default (reversible moves, chunks of what occurs at least "
        "--min-occurrences times) or the paper's (every subsequence); see grammar.operators",
    )
    parser.add_argument(
        "--allow-alike",
        action="store_true",
        help="accept grammars in which two nonterminals derive alike (a rule not in the paper)",
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    induce = subparsers.add_parser("induce", help="induce a PCFG from demonstrations")
    induce.add_argument("demos", help="DEMOS file: one demonstration per line")
    _add_prior_options(induce)
    induce.add_argument(
        "--iterations", type=non_negative_int, default=400, help="proposals per chain (400)"
    )
    induce.add_argument("--seed", type=seed, default=0)
    induce.add_argument(
        "--op-weights", default="", help="eta_op, e.g. merge=1,split=1,chunk=2,insert=2"
    )
    induce.add_argument(
        "--chains", type=positive_int, default=1, help="independent parallel chains"
    )
    induce.add_argument("--search", choices=["mcmc", "beam"], default="mcmc")
    induce.add_argument("--beam-width", type=positive_int, default=3)
    induce.add_argument(
        "--temperature",
        type=float,
        nargs=2,
        metavar=("INITIAL", "FINAL"),
        default=None,
        help="geometric temperature schedule (default 0.3 0.03)",
    )
    induce.add_argument(
        "--min-occurrences",
        type=positive_int,
        default=2,
        help="the default domains chunk only what occurs this often (or whole productions "
        "of rules with several); default 2",
    )
    _add_domain_options(induce)
    induce.add_argument("--follow", help="file of 'a b' lines: terminal b may follow a (merge)")
    induce.add_argument("--names", choices=["readable", "index", "raw"], default="readable")
    induce.add_argument(
        "--trace",
        metavar="FILE",
        help="JSONL trace, one line per iteration (with --chains > 1 one per chain: "
        "t.jsonl -> t.chain0.jsonl, t.chain1.jsonl, ...)",
    )
    induce.add_argument(
        "--out",
        metavar="FILE",
        help="best grammar file, rewritten whenever it improves (with --chains > 1: "
        "b.chain0.pcfg, ... per chain while running, the best of all in FILE at the end)",
    )
    induce.add_argument("--no-progress", action="store_true", help="no progress bar")
    induce.set_defaults(handler=induce_command)

    score = subparsers.add_parser("score", help="log prior, likelihood and posterior of a grammar")
    score.add_argument("grammar", help="grammar file (text format, or .json)")
    score.add_argument("demos", help="DEMOS file")
    _add_prior_options(score)
    score.add_argument("--fit", action="store_true", help="re-estimate probabilities first")
    score.add_argument("--json", action="store_true", help="print JSON")
    score.set_defaults(handler=score_command)

    reproduce = subparsers.add_parser(
        "reproduce",
        help="run one of the paper's experiments (one chain of 400 iterations, continuity on)",
    )
    from envs.registry import paper_task_names

    reproduce.add_argument("experiment", choices=paper_task_names())
    reproduce.add_argument("--seed", type=seed, default=0)
    reproduce.add_argument(
        "--out", default="results", help="output directory (results/): trace, best, summary"
    )
    reproduce.add_argument("--iterations", type=non_negative_int, default=None, help="override 400")
    reproduce.add_argument(
        "--chains", type=positive_int, default=1, help="independent chains (the paper ran 1)"
    )
    from grammar.priors import PRIORS

    reproduce.add_argument("--prior", default="grammar-poisson", choices=list(PRIORS))
    reproduce.add_argument(
        "--temperature",
        type=float,
        nargs=2,
        metavar=("INITIAL", "FINAL"),
        default=None,
        help="geometric temperature schedule (default 0.3 0.03)",
    )
    reproduce.add_argument(
        "--no-follow",
        action="store_true",
        help="merge without the shipped library's continuity relation",
    )
    _add_domain_options(reproduce)
    reproduce.add_argument("--no-progress", action="store_true")
    reproduce.set_defaults(handler=reproduce_command)


def induce_command(args: argparse.Namespace) -> int:
    from grammar.demos import read_demos
    from grammar.induction import InductionSettings, induce
    from grammar.mcmc import TemperatureSchedule
    from grammar.naming import name_nonterminals
    from grammar.proposal import parse_operator_weights
    from grammar.reproduce import SCHEDULE
    from grammar.text import format_grammar, write_grammar
    from primitives.library import read_follow_relation

    demos = read_demos(args.demos)
    schedule = TemperatureSchedule(*args.temperature) if args.temperature else SCHEDULE
    settings = InductionSettings(
        prior=args.prior,
        eta_rules=args.eta_rules,
        eta_productions=args.eta_productions,
        eta_length=args.eta_length,
        operator_weights=parse_operator_weights(args.op_weights),
        iterations=args.iterations,
        seed=args.seed,
        chains=args.chains,
        search=args.search,
        schedule=schedule,
        average=args.likelihood == "average",
        can_follow=read_follow_relation(args.follow) if args.follow else None,
        beam_width=args.beam_width,
        min_occurrences=args.min_occurrences,
        domains=args.domains,
        distinct=not args.allow_alike,
    )
    result = induce(
        demos, settings, trace_path=args.trace, best_path=args.out, progress=not args.no_progress
    )
    grammar = result.grammar
    if args.names != "raw":
        grammar = name_nonterminals(grammar, args.names)
    if args.out:
        write_grammar(grammar, args.out)
    print(format_grammar(grammar), end="")
    print(
        f"# search={args.search} iterations={result.iterations} accepted={result.accepted} "
        f"best_log_posterior={result.log_posterior:.6f} irreversible={result.irreversible}"
    )
    return 0


def score_command(args: argparse.Namespace) -> int:
    from grammar.demos import check_terminals, read_numbered_demos
    from grammar.inside_outside import parse_numbered_demos
    from grammar.posterior import Posterior
    from grammar.priors import make_prior
    from grammar.text import read_grammar

    grammar = read_grammar(args.grammar)
    numbered = read_numbered_demos(args.demos)
    if args.fit:  # re-estimation needs every demonstration in the language
        parse_numbered_demos(grammar, numbered, args.demos, args.grammar)
    else:  # outside the language is a likelihood of 0, an unknown primitive a mistake
        check_terminals(numbered, grammar.terminals, args.demos)
    demos = [demo for _, demo in numbered]
    prior = make_prior(args.prior, args.eta_rules, args.eta_productions, args.eta_length)
    posterior = Posterior(demos, prior, average=args.likelihood == "average")
    score = posterior.score_grammar(grammar, fit=args.fit)
    values = {
        "log_prior": score.log_prior,
        "log_likelihood": score.log_likelihood,
        "log_posterior": score.log_posterior,
    }
    if args.json:
        print(json.dumps({k: v if v != float("-inf") else None for k, v in values.items()}))
    else:
        for key, value in values.items():
            print(f"{key:15} {value:.6f}")
    return 0


def reproduce_command(args: argparse.Namespace) -> int:
    from agents.induction import library_follow_relation, paper_experiment
    from envs.registry import get_task
    from grammar.mcmc import TemperatureSchedule
    from grammar.reproduce import SCHEDULE, accepted_series, reproduce
    from grammar.text import pretty

    relation = None
    if not args.no_follow:
        relation = library_follow_relation(get_task(args.experiment).library_path)
    run = reproduce(
        paper_experiment(args.experiment),
        seed=args.seed,
        out_dir=args.out,
        iterations=args.iterations,
        chains=args.chains,
        progress=not args.no_progress,
        prior=args.prior,
        can_follow=relation,
        domains=args.domains,
        distinct=not args.allow_alike,
        schedule=TemperatureSchedule(*args.temperature) if args.temperature else SCHEDULE,
    )
    print(pretty(run.grammar), end="")
    iterations = run.result.iterations
    print(
        f"# accepted {run.result.accepted}/{iterations} (paper: "
        f"{run.experiment.paper_accepted}/400); best log posterior "
        f"{run.result.log_posterior:.4f}; paper's grammar re-estimated: "
        f"{run.reference.log_posterior:.4f}; the paper's structure: "
        f"{'yes' if run.equals_paper_structure else 'no'}; irreversible proposals "
        f"{run.result.irreversible}; continuity pairs {0 if relation is None else len(relation)}"
    )
    if run.trace_path is not None:
        from experiments.plots import plot_posteriors

        figure = Path(args.out) / f"{args.experiment}.posteriors.png"
        plot_posteriors(accepted_series(run.trace_path), figure, title=args.experiment)
        print(
            f"# trace {run.trace_path}; plot {figure}; "
            f"summary {Path(args.out) / f'{args.experiment}.summary.json'}"
        )
    return 0
