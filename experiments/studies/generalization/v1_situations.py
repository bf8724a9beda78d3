"""How often a sequence agent's language lets it finish a tic-tac-toe v1 turn, exactly, over the
distribution of situations v1 resets to (no physics).

    python -m experiments.studies.generalization.v1_situations DIR:AGENT [DIR:AGENT ...]

For every row of a ``mpgrammar generalization`` run (``DIR/runs/*.json``) it loads the saved
agent and computes its **model-guided success**: the probability, over v1's situations (each
stocked subset of the sources with probability 1/3; 0-6 taken cells, uniformly, then which,
uniformly: ``envs.tictactoe.logic.draw_situation_v1``), that the masked policy completes a turn
of its own language with perfect execution. At the first step the policy draws a pick from its
model's first-primitive distribution restricted to the stocked sources; it then needs a
demonstrated (generated) cell for that pick that is free. A situation in which the model offers
no feasible continuation counts as a failure here, although the agent's uniform fallback among
feasible primitives may still finish a turn by luck; so this bounds the agents' success in
physics from below, up to execution failures. Prints per (agent, count) the mean over seeds.
"""

from __future__ import annotations

import statistics
import sys
from collections.abc import Iterator, Sequence
from itertools import combinations
from math import comb
from pathlib import Path
from typing import Any

from envs.tictactoe.logic import CELLS, SOURCES
from envs.tictactoe.logic import MAX_TAKEN_CELLS as MAX_TAKEN


def situations() -> Iterator[tuple[tuple[str, ...], frozenset[str], float]]:
    """Every v1 situation ``(stocked sources, taken cells, probability)``."""
    subsets = [("near",), ("far",), ("near", "far")]
    for stocked in subsets:
        for n in range(MAX_TAKEN + 1):
            weight = 1.0 / len(subsets) / (MAX_TAKEN + 1) / comb(len(CELLS), n)
            for taken in combinations(CELLS, n):
                yield stocked, frozenset(taken), weight


def model_guided_success(model: Any) -> float:
    """The probability that ``model`` (an ``agents.sequence_policy.SentenceModel`` over v1's
    primitives) completes a turn of its language, over v1's situations (module docstring)."""
    index = {name: i for i, name in enumerate(model.primitive_names)}
    first, _ = model.distribution(())
    cells: dict[str, list[str]] = {}
    for source in SOURCES:
        pick = index[f"pick_{source}"]
        if first[pick] <= 0.0:
            continue
        after_close, _ = model.distribution((pick, index["close"]))
        cells[source] = [c for c in CELLS if after_close[index[f"place_{c}"]] > 0.0]
    total = 0.0
    for stocked, taken, weight in situations():
        offered = {s: float(first[index[f"pick_{s}"]]) for s in stocked if s in cells}
        mass = sum(offered.values())
        if mass <= 0.0:
            continue
        done = sum(p for s, p in offered.items() if any(c not in taken for c in cells[s]))
        total += weight * done / mass
    return total


def main(argv: Sequence[str] | None = None) -> int:
    from agents.errors import AgentError
    from agents.registry import load_agent
    from experiments.studies.errors import StudyError
    from experiments.studies.generalization.report import read_runs

    specs = list(sys.argv[1:] if argv is None else argv)
    if not specs:
        print("usage: python -m experiments.studies.generalization.v1_situations DIR:AGENT ...")
        return 2
    print("| run | agent | k | seeds | model-guided success (mean over seeds) [min, max] |")
    print("|---|---|---:|---:|---:|")
    try:
        for spec in specs:
            directory, _, agent = spec.rpartition(":")
            by_k: dict[int, list[float]] = {}
            for row in read_runs(Path(directory)):
                if row["agent"] != agent:
                    continue
                name = f"{row['task']}-{agent}-k{row['demos']}-seed{row['seed']}"
                policy = load_agent(agent, Path(directory) / "runs" / name / "agent")
                value = model_guided_success(policy.model)
                by_k.setdefault(int(row["demos"]), []).append(value)
            for k, values in sorted(by_k.items()):
                print(
                    f"| {directory} | {agent} | {k} | {len(values)} | "
                    f"{statistics.fmean(values):.3f} [{min(values):.3f}, {max(values):.3f}] |"
                )
    except (AgentError, StudyError) as error:
        print(f"generalization.v1_situations: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
