"""The baseline the paper argues against: best-first beam search over merge and chunk
(Stolcke-style model merging, refs. [12], [11]) under the same posterior.

From the initial grammar, every step expands each grammar of the beam by all of its merges and
its chunks of subsequences that occur at least twice (chunking a sequence that occurs once only
renames it), scores every valid neighbour, and keeps the ``beam_width`` best grammars never seen
before. It stops when a step does not improve the best posterior (or after ``max_steps``). The
search is deterministic; ``seed`` is unused.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from grammar.files import open_trace
from grammar.initial import initial_grammar
from grammar.mcmc import write_best
from grammar.operators.chunk import chunk, chunk_domain
from grammar.operators.merge import merge, merge_domain
from grammar.operators.sequences import sequence_occurrences
from grammar.settings import InductionResult, InductionSettings, make_posterior
from grammar.structure import Structure, structure_problem

MAX_CHUNKS_PER_STATE = 200


def _repeated_chunks(structure: Structure) -> list[tuple[str, ...]]:
    """Chunk candidates occurring >= 2 times, most symbols saved first (at most
    ``MAX_CHUNKS_PER_STATE``)."""
    scored = []
    for sequence in chunk_domain(structure):
        occurrences = sequence_occurrences(structure, sequence)
        if occurrences >= 2:
            scored.append((-(occurrences - 1) * (len(sequence) - 1), sequence))
    scored.sort(key=lambda item: item[0])
    return [sequence for _, sequence in scored[:MAX_CHUNKS_PER_STATE]]


def beam_search(
    demos: Sequence[Sequence[str]],
    settings: InductionSettings,
    trace_path: str | Path | None = None,
    best_path: str | Path | None = None,
    max_steps: int | None = None,
) -> InductionResult:
    """Run the beam search; ``settings.iterations`` bounds the number of steps."""
    posterior = make_posterior(demos, settings)
    start = Structure.from_grammar(initial_grammar(demos))
    start_score = posterior.score(start)
    beam = [(start_score.log_posterior, start)]
    seen: set[Any] = {start.key}
    best, best_score = start, start_score
    expanded = 0
    steps_run = 0
    steps = max_steps if max_steps is not None else settings.iterations
    trace = open_trace(trace_path) if trace_path else None
    try:
        for step in range(1, steps + 1):
            steps_run = step
            candidates = []
            for _, state in beam:
                expanded += 1
                neighbours = [
                    merge(state, a, b) for a, b in merge_domain(state, settings.can_follow)
                ]
                neighbours += [chunk(state, sequence) for sequence in _repeated_chunks(state)]
                for neighbour in neighbours:
                    if neighbour.key in seen or structure_problem(neighbour) is not None:
                        continue
                    seen.add(neighbour.key)
                    score = posterior.score(neighbour)
                    if math.isfinite(score.log_posterior):
                        candidates.append((score.log_posterior, neighbour))
            if not candidates:
                break
            candidates.sort(key=lambda item: -item[0])
            beam = candidates[: settings.beam_width]
            improved = beam[0][0] > best_score.log_posterior
            if improved:
                best = beam[0][1]
                best_score = posterior.score(best)
                if best_path is not None and best_score.grammar is not None:
                    write_best(best_path, best_score.grammar)
            if trace is not None:
                trace.write_line(
                    json.dumps(
                        {
                            "step": step,
                            "candidates": len(candidates),
                            "beam": [lp for lp, _ in beam],
                            "best_log_posterior": best_score.log_posterior,
                        }
                    )
                )
            if not improved:
                break
    finally:
        if trace is not None:
            trace.close()
    assert best_score.grammar is not None
    return InductionResult(
        best_score.grammar,
        best_score.log_posterior,
        expanded,
        steps_run,
        (),
        dict(posterior.seconds),
    )
