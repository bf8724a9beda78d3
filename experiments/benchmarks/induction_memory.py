"""Induction memory against the length of one demonstration (10 -> 2,000 primitives), and what
the limits of :mod:`mpgrammar.limits` do with each length.

For each length L: one random demonstration over 50 terminals (seed 0); the chunk-domain size
``L (L - 1) (L + 4) / 6`` symbols that ``MPGRAMMAR_MAX_INDUCTION_SYMBOLS`` bounds; the verdict of
the limits at their defaults (accepted, or refused before any work, and by which limit); for the
accepted lengths one MCMC iteration of ``grammar.induction.induce`` run in a fresh process, its
seconds and its peak resident memory above the process's base; for the refused ones the time
the refusal took, and the memory the run would need, projected from the bytes per chunk-domain
symbol measured at the longest accepted length (marked as projected, never run). Last, the worst
case within the defaults of both induction limits (1,000 distinct demonstrations of 55), whose
peak is the induction's stated memory bound.

Run: ``mpgrammar bench induction`` (after the timing tables of :mod:`induction`).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np

from grammar.demos import check_induction_size, parse_numbered_demos
from mpgrammar.limits import LimitError, induction_symbols

LENGTHS = (10, 50, 100, 200, 500, 1000, 2000)
TERMINALS = 50

_CHILD = """
import json, resource, sys, time
import numpy as np
from grammar.induction import InductionSettings, induce
length = int(sys.argv[1])
rng = np.random.default_rng(0)
count = int(sys.argv[2])
demos = [tuple(f"t{k}" for k in rng.integers(0, int(sys.argv[3]), length)) for _ in range(count)]
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
clock = time.perf_counter()
induce(demos, InductionSettings(iterations=1, seed=0))
seconds = time.perf_counter() - clock
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"seconds": seconds, "base_kb": base, "peak_kb": peak}))
"""


def demonstration_text(length: int) -> str:
    """The DEMOS text of the benchmark's demonstration of ``length`` primitives."""
    rng = np.random.default_rng(0)
    return " ".join(f"t{k}" for k in rng.integers(0, TERMINALS, length)) + "\n"


def verdict(length: int) -> tuple[str, float]:
    """What the default limits say about a DEMOS file of one demonstration of ``length``:
    ``("accepted", seconds)`` or ``("refused by <variable>", seconds)`` (read and check)."""
    clock = time.perf_counter()
    try:
        numbered = parse_numbered_demos(demonstration_text(length), "bench.demos")
        check_induction_size(numbered, "bench.demos")
    except LimitError as error:
        variable = str(error).split("raise it with ", 1)[1].split("=", 1)[0]
        return f"refused by {variable}", time.perf_counter() - clock
    return "accepted", time.perf_counter() - clock


def measure(length: int, count: int = 1) -> dict[str, float]:
    """One iteration of the induction on ``count`` random demonstrations of ``length``, in a
    fresh process (its peak resident memory is the run's alone)."""
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, str(length), str(count), str(TERMINALS)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def memory_table(lengths: tuple[int, ...] = LENGTHS) -> str:
    lines = [
        "| length | chunk-domain symbols | default limits | check ms | 1 iteration s "
        "| peak above base MB |",
        "|---|---|---|---|---|---|",
    ]
    bytes_per_symbol = None
    for length in lengths:
        symbols = induction_symbols([length])
        outcome, check_s = verdict(length)
        if outcome == "accepted":
            run = measure(length)
            above_mb = (run["peak_kb"] - run["base_kb"]) / 1024
            if symbols >= 100_000:
                bytes_per_symbol = above_mb * 2**20 / symbols
            cells = f"{run['seconds']:.2f} | {above_mb:.0f}"
        else:
            projected = (
                f"~{bytes_per_symbol * symbols / 2**20:,.0f} (projected, "
                f"{bytes_per_symbol:.1f} B/symbol)"
                if bytes_per_symbol
                else "not run"
            )
            cells = f"not run | {projected}"
        lines.append(f"| {length} | {symbols:,} | {outcome} | {1000 * check_s:.1f} | {cells} |")
    return "\n".join(lines)


def worst_case_line(length: int = 55, count: int = 1_000) -> str:
    """The worst case within the default induction limits: its peak is the stated bound."""
    run = measure(length, count)
    above_mb = (run["peak_kb"] - run["base_kb"]) / 1024
    return (
        f"Worst case within the defaults ({count:,} distinct demonstrations of {length}, "
        f"{count * induction_symbols([length]):,} chunk-domain symbols): one iteration "
        f"{run['seconds']:.1f} s, peak {above_mb:.0f} MB above base."
    )


def main() -> int:
    print("\n### Induction memory against the length of one demonstration (50 terminals)\n")
    print(memory_table())
    print()
    print(worst_case_line())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
