"""Golden chains: a change that alters the paper's chain (operators, domains, proposal
probabilities, the random stream, the posterior) fails here.

Each golden file in ``golden/`` holds one line per iteration of a fixed run: the operator,
whether the move was valid and accepted, log q forward and reverse (12 significant digits), the
log posterior (10) and the move, then the best log posterior. The reproductions are ``mpgrammar
reproduce tictactoe --seed 0`` and ``reproduce toolbox --seed 0`` (the golden files were
written from their traces by the code before the operators became classes; byte-identical
traces then); the third run, with many merges and splits accepted, is :data:`GRID`. After an
intended change, rewrite them with ``python tests/grammar/test_chain_golden.py`` from the
repository root and say why in the commit.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

GOLDEN = Path(__file__).resolve().parent / "golden"

GRID = [tuple(d.split()) for d in ["p a x q", "p b x q", "p a y q", "p b y q"]]
"""Four demonstrations whose factored grammars a chain at T = 1 reaches by merges and splits."""


def _number(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def chain_lines(trace: Path) -> list[str]:
    """The golden form of a JSONL trace (see the module docstring)."""
    lines = []
    best = None
    for text in trace.read_text().splitlines():
        record = json.loads(text)
        best = record["best_log_posterior"]
        lines.append(
            " ".join(
                [
                    str(record["iteration"]),
                    record["operator"],
                    "valid" if record["valid"] else "invalid",
                    "accepted" if record["accepted"] else "rejected",
                    _number(record["log_q_forward"], 12),
                    _number(record["log_q_reverse"], 12),
                    _number(record["log_posterior"], 10),
                    record["move"],
                ]
            )
        )
    lines.append(f"best {_number(best, 10)}")
    return lines


def _reproduce(task: str, out: Path) -> Path:
    from agents.induction import library_follow_relation, paper_experiment
    from envs.registry import get_task
    from grammar.reproduce import reproduce

    relation = library_follow_relation(get_task(task).library_path)
    run = reproduce(paper_experiment(task), seed=0, out_dir=out, can_follow=relation)
    assert run.trace_path is not None
    return run.trace_path


def _grid(out: Path) -> Path:
    from grammar.induction import InductionSettings, induce
    from grammar.mcmc import TemperatureSchedule

    settings = InductionSettings(
        prior="grammar-poisson-product",
        eta_rules=3,
        eta_productions=2,
        eta_length=2,
        iterations=300,
        seed=0,
        schedule=TemperatureSchedule(1.0, 1.0),
        domains="paper",
    )
    trace = out / "grid.trace.jsonl"
    induce(GRID, settings, trace_path=trace)
    return trace


RUNS = {
    "reproduce-tictactoe-seed0": lambda out: _reproduce("tictactoe", out),
    "reproduce-toolbox-seed0": lambda out: _reproduce("toolbox", out),
    "grid-paper-seed0": _grid,
}


@pytest.mark.parametrize("name", sorted(RUNS))
def test_the_chain_is_the_golden_one(name: str, tmp_path: Path) -> None:
    expected = (GOLDEN / f"{name}.txt").read_text().splitlines()
    found = chain_lines(RUNS[name](tmp_path))
    first = next((i for i, (a, b) in enumerate(zip(found, expected, strict=False)) if a != b), None)
    assert first is None and len(found) == len(expected), (
        f"iteration {first}: {found[first] if first is not None else len(found)} != "
        f"{expected[first] if first is not None else len(expected)}"
    )


def test_the_golden_runs_cover_every_operator_accepted() -> None:
    """The golden chains are only a check of what they contain: every operator accepted."""
    accepted = set()
    for name in RUNS:
        for line in (GOLDEN / f"{name}.txt").read_text().splitlines()[1:-1]:
            fields = line.split()
            if fields[3] == "accepted":
                accepted.add(fields[1])
    assert accepted == {"merge", "split", "chunk", "insert"}


if __name__ == "__main__":
    import tempfile

    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # this checkout's code
    GOLDEN.mkdir(exist_ok=True)
    for run_name in sys.argv[1:] or sorted(RUNS):
        with tempfile.TemporaryDirectory() as folder:
            text = "\n".join(chain_lines(RUNS[run_name](Path(folder)))) + "\n"
        (GOLDEN / f"{run_name}.txt").write_text(text)
        print(f"wrote {GOLDEN / run_name}.txt")
