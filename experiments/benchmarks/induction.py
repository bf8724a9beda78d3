"""Induction benchmark: seconds per iteration (proposal / parse / re-estimation / likelihood /
prior) for both experiments, then the cost against the number and the length of demonstrations.

Run: ``mpgrammar bench induction`` (one chain each, the reproduce settings of every task with
the paper's, ``agents.induction.paper_experiment``). Prints Markdown tables.
"""

from __future__ import annotations

import time

import numpy as np

from agents.induction import paper_experiment, paper_settings
from envs.registry import paper_task_names
from grammar.demos import read_demos
from grammar.induction import induce
from grammar.sampling import sample_many
from grammar.text import read_grammar

PARTS = ("proposal", "parse", "reestimation", "likelihood", "prior")


def _run(
    name: str, demos: list[tuple[str, ...]], iterations: int, seed: int = 0
) -> dict[str, float]:
    settings = paper_settings(name, seed, iterations)
    clock = time.perf_counter()
    result = induce(demos, settings)
    seconds = dict(result.seconds)
    seconds["wall"] = time.perf_counter() - clock
    seconds["accepted"] = result.accepted
    return seconds


def experiments_table(seeds: int = 3) -> str:
    lines = [
        "| experiment | seed | total s (400 it.) | ms/it | "
        + " | ".join(f"{p} ms/it" for p in PARTS)
        + " | accepted |",
        "|---" * (5 + len(PARTS)) + "|",
    ]
    for name in paper_task_names():
        demos = read_demos(paper_experiment(name).demos_path)
        for seed in range(seeds):
            s = _run(name, demos, 400, seed)
            parts = " | ".join(f"{1000 * s[p] / 400:.2f}" for p in PARTS)
            lines.append(
                f"| {name} | {seed} | {s['wall']:.2f} | {1000 * s['wall'] / 400:.2f} | {parts} "
                f"| {int(s['accepted'])} |"
            )
    return "\n".join(lines)


def demos_count_table(iterations: int = 100) -> str:
    lines = [
        f"| source grammar | demos | distinct | s ({iterations} it.) | parse+re-est. s |",
        "|---|---|---|---|---|",
    ]
    for name in paper_task_names():
        reference = paper_experiment(name).reference_path
        grammar = read_grammar(reference)
        for count in (10, 100, 1000):
            demos = sample_many(grammar, count, np.random.default_rng(count))
            s = _run(name, demos, iterations)
            lines.append(
                f"| {reference.name} | {count} | {len(set(demos))} | {s['wall']:.2f} "
                f"| {s['parse'] + s['reestimation']:.2f} |"
            )
    return "\n".join(lines)


REPEATED_TURNS = """
START -> TURN [0.6] | TURN START [0.4]
TURN -> take_board close_board give_board open_board home [0.5]
     | take_screw close_screw give_screw open_screw home [0.5]
"""


def distinct_table(iterations: int = 100) -> str:
    """Demonstrations with many distinct sequences: 1 + Geometric(0.6) board/screw turns."""
    from grammar.text import parse_grammar

    grammar = parse_grammar(REPEATED_TURNS)
    lines = [
        f"| demos | distinct | s ({iterations} it.) | parse+re-est. s |",
        "|---|---|---|---|",
    ]
    for count in (10, 30, 100):
        demos = sample_many(grammar, count, np.random.default_rng(count))
        s = _run("toolbox", demos, iterations)
        lines.append(
            f"| {count} | {len(set(demos))} | {s['wall']:.2f} | "
            f"{s['parse'] + s['reestimation']:.2f} |"
        )
    return "\n".join(lines)


def length_table(iterations: int = 100) -> str:
    """Three toolbox-like demonstrations of ``blocks`` board/screw hand-overs each."""
    board = ("take_board", "close_board", "give_board", "open_board", "home")
    screw = ("take_screw", "close_screw", "give_screw", "open_screw", "home")
    rng = np.random.default_rng(0)
    lines = [f"| blocks | length | s ({iterations} it.) | ms/it |", "|---|---|---|---|"]
    for blocks in (2, 4, 8, 16):
        demos = [
            tuple(s for b in rng.integers(0, 2, size=blocks) for s in (board if b else screw))
            for _ in range(3)
        ]
        s = _run("toolbox", demos, iterations)
        lines.append(
            f"| {blocks} | {5 * blocks} | {s['wall']:.2f} | {1000 * s['wall'] / iterations:.1f} |"
        )
    return "\n".join(lines)


def main() -> int:
    print("### Both experiments, one chain of 400 iterations\n")
    print(experiments_table())
    print("\n### Cost against the number of demonstrations (sampled from the paper's grammars)\n")
    print(demos_count_table())
    print("\n### Many distinct demonstrations (toolbox settings)\n")
    print(distinct_table())
    print("\n### Cost against the length of the demonstrations (3 demonstrations)\n")
    print(length_table())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
