"""Metropolis-Hastings: detailed balance on enumerable problems, reproducibility, traces."""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from grammar.demos import read_demos
from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.induction import InductionSettings, induce, make_posterior
from grammar.initial import initial_grammar
from grammar.mcmc import MetropolisHastings, TemperatureSchedule
from grammar.proposal import ProposalDistribution
from grammar.structure import Structure, structure_problem
from grammar.text import parse_grammar, read_grammar

ROOT = Path(__file__).resolve().parents[2]


def neighbours(state: Structure, proposal: ProposalDistribution) -> list[tuple[str, Structure]]:
    """Every valid structure one move away: every move of every operator of the table."""
    domains = proposal.domains(state)
    out = [
        (operator.name, operator.apply(state, move))
        for operator in proposal.operators
        for element in domains[operator.name]
        for move in operator.moves(state, element, proposal.settings)
    ]
    return [(op, s) for op, s in out if structure_problem(s) is None]


def reachable(demos, proposal, posterior, start=None):  # type: ignore[no-untyped-def]
    """The states the chain can move between (both directions have positive probability)."""
    if start is None:
        start = Structure.from_grammar(initial_grammar(demos))
    states = {start.key: start}
    frontier = [start]
    while frontier:
        state = frontier.pop()
        for op, other in neighbours(state, proposal):
            if other.key in states or not math.isfinite(posterior.score(other).log_posterior):
                continue
            forward = proposal.log_probability(op, state, other)
            backward = proposal.log_probability(proposal.operator(op).reverse, other, state)
            if forward > -math.inf and backward > -math.inf:
                states[other.key] = other
                frontier.append(other)
        assert len(states) < 60, "the test problem should stay enumerable"
    return start, states


PAIRS = "START -> A x | B y\nA -> a\nB -> b"


@pytest.mark.parametrize(
    ("demos", "weights", "expected_states", "prior", "domains", "start"),
    [
        # DEMO1 over every bracketing of a b c d with >= 2 symbols per rule: 11 (super-Catalan).
        (
            [("a", "b", "c", "d")],
            {"merge": 0, "split": 0},
            11,
            "grammar-poisson",
            "reversible",
            None,
        ),
        (
            [("a", "b", "c", "d")],
            {"merge": 0, "split": 0},
            11,
            "grammar-poisson-product",
            "reversible",
            None,
        ),
        # START -> A x | B y merged to START -> M x | M y (M occurs twice, so it can be split),
        # and the splits of M that keep both demonstrations (two variants of a production allow
        # e.g. START -> N2 x | N3 y with N2 -> a, N3 -> a | b), and their merges: 36 states.
        # (With the demonstrations a x, b y alone and grammar-poisson this chain mixes too
        # slowly for 12,000 iterations: 4 % accepted, total variation 0.30, 0.13 at 48,000.)
        (
            [("a", "x"), ("b", "y"), ("a", "x")],
            {"chunk": 0, "insert": 0},
            36,
            "grammar-poisson-product",
            "paper",
            PAIRS,
        ),
    ],
)
def test_detailed_balance_visits_match_the_posterior(
    demos, weights, expected_states, prior, domains, start
) -> None:  # type: ignore[no-untyped-def]
    """Seed 7, 12,000 iterations at T = 1: the visit frequencies are within total-variation
    distance 0.05 of the normalised posterior over the enumerated reachable grammars."""
    settings = InductionSettings(prior=prior, eta_rules=3, eta_productions=2, eta_length=2)
    posterior = make_posterior(demos, settings)
    proposal = ProposalDistribution(weights, domains=domains)
    first = None if start is None else Structure.from_grammar(parse_grammar(start))
    start, states = reachable(demos, proposal, posterior, first)
    assert len(states) == expected_states, len(states)
    log_post = {key: posterior.score(s).log_posterior for key, s in states.items()}
    top = max(log_post.values())
    total = sum(math.exp(v - top) for v in log_post.values())
    target = {key: math.exp(v - top) / total for key, v in log_post.items()}
    sampler = MetropolisHastings(posterior, proposal, TemperatureSchedule(1.0, 1.0))
    iterations = 12_000
    result = sampler.run(start, iterations, np.random.default_rng(7), record_visits=True)
    assert set(result.visits) <= set(states)
    distance = 0.5 * sum(
        abs(result.visits.get(key, 0) / iterations - p) for key, p in target.items()
    )
    assert distance < 0.05, (distance, sorted(target.values()))


def test_runs_are_reproducible_and_the_trace_is_complete(tmp_path: Path) -> None:
    demos = [tuple(line.split()) for line in ["a b c d", "a b d", "c d a b"]]
    settings = InductionSettings(iterations=60, seed=5)
    first, second = tmp_path / "one.jsonl", tmp_path / "two.jsonl"
    best = tmp_path / "best.pcfg"
    result = induce(demos, settings, trace_path=first, best_path=best)
    induce(demos, settings, trace_path=second)
    assert first.read_text() == second.read_text()
    records = [json.loads(line) for line in first.read_text().splitlines()]
    assert len(records) == 61 and records[0]["operator"] == "initial"
    assert sum(r["accepted"] for r in records[1:]) == result.accepted
    assert set(records[1]["log_prior"] or {}) <= {
        "grammar-poisson",
        "grammar-poisson-product",
        "mdl",
        "poisson-mdl",
        "avg-poisson",
    }
    best_seen = max(r["log_posterior"] for r in records if r["accepted"])
    assert result.log_posterior == pytest.approx(best_seen)
    assert Structure.from_grammar(parse_grammar(best.read_text())) == Structure.from_grammar(
        result.grammar
    )


def test_chains_run_in_parallel_and_the_best_is_returned(tmp_path: Path) -> None:
    demos = [("a", "b", "c"), ("a", "b", "d")]
    settings = InductionSettings(iterations=30, seed=1, chains=2)
    result = induce(demos, settings, trace_path=tmp_path / "t.jsonl")
    assert len(result.chains) == 2
    assert result.log_posterior == max(c.best_log_posterior for c in result.chains)
    assert (tmp_path / "t.chain0.jsonl").exists() and (tmp_path / "t.chain1.jsonl").exists()
    assert (tmp_path / "t.chain0.jsonl").read_text() != (tmp_path / "t.chain1.jsonl").read_text()


def test_beam_search_improves_on_the_initial_grammar() -> None:
    demos = [tuple(d.split()) for d in ["a b c a b", "a b c", "c a b"]]
    settings = InductionSettings(search="beam", iterations=20)
    result = induce(demos, settings)
    posterior = make_posterior(demos, settings)
    initial = posterior.score(Structure.from_grammar(initial_grammar(demos))).log_posterior
    assert result.log_posterior > initial


def test_an_interrupted_run_leaves_a_valid_trace_and_best_grammar(tmp_path: Path) -> None:
    trace, best = tmp_path / "trace.jsonl", tmp_path / "best.pcfg"
    command = [
        sys.executable,
        "-m",
        "experiments.cli",
        "induce",
        str(ROOT / "envs/toolbox/data/toolbox.demos"),
        "--iterations",
        "100000",
        "--trace",
        str(trace),
        "--out",
        str(best),
        "--no-progress",
    ]
    process = subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if trace.exists() and trace.read_text().count("\n") >= 20:
                break
            time.sleep(0.2)
        os.kill(process.pid, signal.SIGKILL)
    finally:
        process.wait()
    lines = trace.read_text().splitlines()
    assert len(lines) >= 20
    # Every complete line parses (at most the last one can be cut off by the kill).
    for line in lines[:-1]:
        json.loads(line)
    grammar = parse_grammar(best.read_text())
    assert grammar.start == "START"
    assert structure_problem(Structure.from_grammar(grammar)) is None
    # The best grammar so far still derives every demonstration.
    parser = EarleyParser(grammar)
    demos = read_demos(ROOT / "envs/toolbox/data/toolbox.demos")
    assert all(parser.parse(demo).parse_count > 0 for demo in demos)


def test_traces_do_not_depend_on_the_string_hash_seed(tmp_path: Path) -> None:
    """Bit-for-bit reproducibility across processes: no choice depends on set/hash order."""
    outputs = []
    for hash_seed in ("1", "2"):
        trace = tmp_path / f"trace{hash_seed}.jsonl"
        command = [
            sys.executable, "-m", "experiments.cli", "induce",
            str(ROOT / "envs/tictactoe/data/tictactoe.demos"), "--iterations", "80", "--seed", "4",
            "--trace", str(trace), "--no-progress",
        ]  # fmt: skip
        environment = {**os.environ, "PYTHONHASHSEED": hash_seed}
        subprocess.run(command, cwd=ROOT, env=environment, check=True, capture_output=True)
        outputs.append(trace.read_text())
    assert outputs[0] == outputs[1]


def test_beam_search_reports_the_steps_it_ran() -> None:
    demos = [tuple(d.split()) for d in ["a b c a b", "a b c", "c a b"]]
    result = induce(demos, InductionSettings(search="beam", iterations=50))
    # It stops at the first step without improvement, long before 50 on three short demos.
    assert 1 <= result.iterations < 50
    assert induce(demos, InductionSettings(search="beam", iterations=1)).iterations == 1


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"chains": 0}, "chains must be >= 1, got 0"),
        ({"iterations": -1}, "iterations must be >= 0, got -1"),
        ({"beam_width": 0}, "beam_width must be >= 1, got 0"),
        ({"min_occurrences": 0}, "min_occurrences must be >= 1, got 0"),
        ({"search": "anneal"}, "unknown search 'anneal'"),
    ],
)
def test_bad_settings_raise(settings: dict[str, Any], message: str) -> None:
    with pytest.raises(GrammarError, match=message):
        InductionSettings(**settings)


@pytest.mark.parametrize(
    ("initial", "final"), [(0.0, 1.0), (-1.0, 0.1), (math.nan, 0.1), (1, math.inf)]
)
def test_temperatures_must_be_positive_and_finite(initial: float, final: float) -> None:
    with pytest.raises(GrammarError, match="temperature .* must be positive and finite"):
        TemperatureSchedule(initial, final)


def _live_members(group: int) -> list[int]:
    """Pids of the processes of ``group`` that are not zombies (Linux /proc)."""
    members = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == group and fields[0] != "Z":
                members.append(int(entry.name))
    return members


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize(
    ("target", "signal_number"),
    [("parent", signal.SIGINT), ("parent", signal.SIGTERM), ("group", signal.SIGINT)],
)
def test_interrupting_the_parent_alone_stops_every_chain(
    tmp_path: Path, target: str, signal_number: int
) -> None:
    """kill -INT / kill of the parent process only, and Ctrl-C (SIGINT to the whole group): no
    worker chain runs on, and no traceback. Waits at most 60 s for each state (a liveness bound,
    not a timing)."""
    trace = tmp_path / "t.jsonl"
    command = [
        sys.executable, "-m", "experiments.cli", "induce",
        str(ROOT / "envs/toolbox/data/toolbox.demos"), "--iterations", "1000000",
        "--chains", "2", "--trace", str(trace), "--no-progress",
    ]  # fmt: skip
    errors = (tmp_path / "stderr.txt").open("w")
    process = subprocess.Popen(
        command,
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=errors,
        start_new_session=True,
        # A runner started in the background of a shell ignores SIGINT, and so would the child.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # noqa: PLW1509
    )
    chain_traces = [tmp_path / "t.chain0.jsonl", tmp_path / "t.chain1.jsonl"]
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not all(
            t.exists() and t.read_text().count("\n") >= 5 for t in chain_traces
        ):
            time.sleep(0.2)
        if target == "group":
            os.killpg(process.pid, signal_number)
        else:
            process.send_signal(signal_number)
        status = process.wait(timeout=60)
        assert status == (130 if signal_number == signal.SIGINT else -signal.SIGTERM)
        deadline = time.monotonic() + 60
        while _live_members(process.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert _live_members(process.pid) == []
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait()
        errors.close()
    if signal_number == signal.SIGINT:
        assert (tmp_path / "stderr.txt").read_text() == "mpgrammar induce: interrupted\n"
    for path in chain_traces:
        lines = path.read_text().splitlines()
        assert len(lines) >= 5
        for line in lines[:-1]:
            json.loads(line)


@pytest.mark.parametrize("chains", [1, 2])
def test_best_grammar_files_ending_in_json_are_json(tmp_path: Path, chains: int) -> None:
    demos = [tuple(d.split()) for d in ["a b c a b", "a b c", "c a b"]]
    best = tmp_path / "best.json"
    result = induce(demos, InductionSettings(iterations=20, chains=chains), best_path=best)
    assert read_grammar(best) == result.grammar
    if chains == 2:  # the per-chain files written while running, too
        for k in range(2):
            assert read_grammar(tmp_path / f"best.chain{k}.json") == result.chains[k].best
