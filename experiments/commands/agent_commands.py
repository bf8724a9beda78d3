"""``mpgrammar train | evaluate | compare``: the agents on the primitive-level tasks (``compare``:
the study ``experiments.studies.compare``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from agents.registry import AGENT_KINDS, agent_names
from experiments.cli_checks import add_ppo_settings, positive_int, seed


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg,unused-ignore]
    train = subparsers.add_parser("train", help="train a PPO gating agent on a task")
    train.add_argument("--agent", required=True, choices=agent_names(trainable=True))
    train.add_argument("--env", required=True, help="env ID, e.g. MPGrammar/TicTacToeTurn-v0")
    train.add_argument(
        "--steps", type=positive_int, required=True, help="training budget in env steps"
    )
    train.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    train.add_argument("--out", required=True, help="output directory")
    train.add_argument("--grammar", help="grammar file for the grammar-ppo mask")
    train.add_argument(
        "--eval-every", type=positive_int, default=500, help="env steps between evals"
    )
    train.add_argument(
        "--eval-episodes", type=positive_int, default=20, help="episodes per evaluation"
    )
    train.add_argument(
        "--n-envs",
        type=positive_int,
        default=1,
        help="training envs (default 1; more collect each rollout on both cores)",
    )
    train.add_argument(
        "--vec-env",
        choices=("grouped", "subproc", "dummy"),
        default="grouped",
        help="SB3 VecEnv for --n-envs > 1 (default grouped: 2 worker processes)",
    )
    train.add_argument(
        "--stop",
        action="store_true",
        help="stop at the first evaluation after step 0 with success >= 0.9",
    )
    add_ppo_settings(train)
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(handler=train_command)

    evaluate = subparsers.add_parser("evaluate", help="evaluate an agent: success with a 95%% CI")
    evaluate.add_argument("--agent", required=True, choices=agent_names())
    evaluate.add_argument("--env", required=True, help="env ID, e.g. MPGrammar/TicTacToeTurn-v0")
    evaluate.add_argument("--model", help="a saved agent directory (train's OUT/agent)")
    evaluate.add_argument("--grammar", help="pcfg: a grammar file instead of --model")
    evaluate.add_argument(
        "--episodes", type=positive_int, default=100, help="episodes (default 100)"
    )
    evaluate.add_argument("--seed", type=seed, default=0, help="first reset seed (default 0)")
    evaluate.add_argument("--deterministic", action="store_true", help="greedy actions")
    evaluate.add_argument("--no-masks", action="store_true", help="pcfg: ignore action masks")
    evaluate.add_argument(
        "--mode", choices=("closed-loop", "open-loop"), default="closed-loop", help="pcfg mode"
    )
    evaluate.add_argument("--json", action="store_true", help="print JSON")
    evaluate.add_argument(
        "--trust-pickle",
        action="store_true",
        help="PPO agents: load SB3's model.zip with SB3's loader, which unpickles (runs) what "
        "the file holds; only for files you trust (needed for agents saved before format 2)",
    )
    evaluate.set_defaults(handler=evaluate_command)

    from envs.registry import task_names
    from experiments.studies.compare.settings import compare_settings

    settings = compare_settings()
    compare = subparsers.add_parser(
        "compare", help="every agent on every task over seeds: the comparison table"
    )
    compare.add_argument("--budget", choices=list(settings.budgets), default="ci")
    compare.add_argument("--seeds", type=positive_int, help="number of seeds (budget default)")
    compare.add_argument("--out", default="results/compare", help="output directory")
    compare.add_argument("--ray", metavar="ADDRESS", help="run jobs on Ray ('auto' or address)")
    compare.add_argument(
        "--workers", type=positive_int, help="local processes (default: CPU count)"
    )
    compare.add_argument(
        "--tasks",
        nargs="+",
        default=list(settings.compared_tasks()),
        help=f"of {', '.join(task_names())}",
    )
    compare.add_argument(
        "--agents",
        nargs="+",
        default=None,
        help=f"of {', '.join(agent_names())} (default: on each task those its budget lists)",
    )
    compare.set_defaults(handler=compare_command)


def _language(env_id: str) -> tuple[tuple[str, ...], ...]:
    from envs.registry import task_for_env

    task = task_for_env(env_id)
    return task.language if task is not None else ()


def train_command(args: argparse.Namespace) -> int:
    from agents.errors import AgentError
    from agents.gating import make_primitive_env
    from agents.training import train_gating
    from experiments.studies.twins.tuning import tuned_ppo_kwargs_for_env
    from grammar.text import read_grammar

    if AGENT_KINDS[args.agent].uses_grammar and not args.grammar:
        raise AgentError(f"{args.agent} needs --grammar FILE")
    grammar = read_grammar(args.grammar) if args.grammar else None
    make_primitive_env(args.env).close()  # a mistaken --env fails here, before any training
    result = train_gating(
        args.agent,
        args.env,
        args.steps,
        args.seed,
        args.out,
        grammar=grammar,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        language=_language(args.env),
        progress_bar=not args.no_progress,
        ppo_kwargs=dict(args.set) or None,
        n_envs=args.n_envs,
        vec_env=args.vec_env,
        stop_on_success=args.stop,
        ppo_defaults=tuned_ppo_kwargs_for_env(args.env),
    )
    final = result.final
    reached = "not reached" if result.steps_to_threshold is None else result.steps_to_threshold
    print(
        f"{args.agent} on {args.env}: {result.env_steps} env steps, "
        f"{result.physics_steps} physics steps, {result.wall_clock_s:.1f} s; final success "
        f"{final.success_rate:.2f} [{final.success_low:.2f}, {final.success_high:.2f}] "
        f"over {final.episodes} episodes; env steps to 90%: {reached}"
    )
    print(f"learning curve: {Path(args.out) / 'learning_curve.csv'}")
    print(f"checkpoint: {Path(args.out) / 'agent'}")
    return 0


def _load_for_evaluation(args: argparse.Namespace, env: Any, grammar: Any) -> Any:
    import numpy as np

    from agents.errors import AgentError
    from agents.gating import GatingAgent
    from agents.pcfg_policy import PCFGPolicy
    from agents.registry import load_agent
    from agents.saved import saved_kind

    rng = np.random.default_rng(args.seed)
    primitive_names = env.get_wrapper_attr("primitive_names")
    if args.agent == "pcfg":
        if grammar is None:
            grammar = PCFGPolicy.load(args.model).grammar
        return PCFGPolicy(grammar, primitive_names, not args.no_masks, args.mode, rng)
    kind = saved_kind(args.model)
    if kind != args.agent:
        raise AgentError(f"{args.model}: holds a {kind} agent, not {args.agent}")
    if not AGENT_KINDS[kind].trainable:
        return load_agent(kind, args.model, rng)
    agent = GatingAgent.load(args.model, trust_pickle=args.trust_pickle)
    agent.check_env(env, args.env)
    agent.model.set_random_seed(args.seed)
    return agent


def evaluate_command(args: argparse.Namespace) -> int:
    from agents.errors import AgentError
    from agents.evaluation import evaluate_agent
    from agents.gating import configure_torch, make_primitive_env
    from grammar.text import read_grammar

    if args.agent == "pcfg" and not (args.grammar or args.model):
        raise AgentError("--agent pcfg needs --grammar FILE or --model DIR")
    if args.agent != "pcfg" and not args.model:
        raise AgentError(f"--agent {args.agent} needs --model DIR (train's OUT/agent)")
    grammar = read_grammar(args.grammar) if args.grammar else None
    configure_torch()
    env = make_primitive_env(args.env)
    agent = _load_for_evaluation(args, env, grammar)
    result = evaluate_agent(
        agent, env, args.episodes, args.seed, args.deterministic, _language(args.env)
    )
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    print(
        f"{args.agent} on {args.env}, {result.episodes} episodes from seed {args.seed}:\n"
        f"  success        {result.success_rate:.3f}  95% CI [{result.success_low:.3f}, "
        f"{result.success_high:.3f}]\n"
        f"  mean return    {result.mean_return:.3f}\n"
        f"  mean length    {result.mean_length:.2f} primitives\n"
        f"  coverage       {result.distinct_valid} / {result.language_size} valid sequences "
        f"({result.distinct_successful} distinct successful sequences)\n"
        f"  cost           {result.env_steps} env steps, {result.physics_steps} physics steps, "
        f"{result.wall_clock_s:.1f} s"
    )
    return 0


def compare_command(args: argparse.Namespace) -> int:
    from experiments.studies.compare.grid import compare

    def progress(message: str) -> None:
        print(f"compare: {message}", file=sys.stderr, flush=True)

    result = compare(
        budget=args.budget,
        seeds=args.seeds,
        out_dir=args.out,
        ray_address=args.ray,
        workers=args.workers,
        tasks=args.tasks,
        agents=args.agents,
        progress=progress,
    )
    print(result.markdown)
    print(
        f"written: {result.out_dir}/comparison.md, comparison.csv, learning_curves.png, "
        "curves_TASK.png"
    )
    if result.failures:
        print(f"mpgrammar compare: {len(result.failures)} job(s) failed", file=sys.stderr)
        return 1
    return 0
