"""The paper's experiments with its settings reach grammars at least as good as its own."""

from __future__ import annotations

from pathlib import Path

import pytest

from grammar.earley import EarleyParser
from grammar.model import Grammar
from grammar.reproduce import accepted_series, reproduce

DATA = Path(__file__).resolve().parents[2] / "experiments" / "data"


def language(grammar: Grammar, max_length: int) -> set[tuple[str, ...]]:
    """Every sentence of at most ``max_length`` symbols (each symbol derives >= 1 terminal)."""
    rules = grammar.rules()
    sentences: set[tuple[str, ...]] = set()
    stack: list[tuple[str, ...]] = [(grammar.start,)]
    seen: set[tuple[str, ...]] = set()
    while stack:
        form = stack.pop()
        index = next((i for i, s in enumerate(form) if s in rules), None)
        if index is None:
            sentences.add(form)
            continue
        for production in rules[form[index]]:
            new = form[:index] + production.rhs + form[index + 1 :]
            if len(new) <= max_length and new not in seen:
                seen.add(new)
                stack.append(new)
    return sentences


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tictactoe_reaches_fig_4b(seed: int) -> None:
    run = reproduce("tictactoe", DATA, seed=seed)
    assert run.result.log_posterior >= run.reference.log_posterior - 1e-9
    # Its language is exactly the four demonstrated turns (nothing longer than 12 either).
    assert language(run.grammar, 12) == set(run.demos)


@pytest.mark.parametrize("seed", [0, 1])
def test_toolbox_reaches_fig_8(seed: int, tmp_path: Path) -> None:
    run = reproduce("toolbox", DATA, seed=seed, out_dir=tmp_path)
    assert run.result.log_posterior >= run.reference.log_posterior
    parser = EarleyParser(run.grammar)
    assert all(parser.parse(demo).parse_count > 0 for demo in run.demos)
    assert run.trace_path is not None and run.trace_path.exists()
    series = accepted_series(run.trace_path)
    assert len(series["index"]) == run.result.chains[int(run.trace_path.stem[-1])].accepted + 1
    for key in ("posterior:grammar-poisson", "posterior:mdl", "likelihood"):
        assert sum(series[key]) == pytest.approx(1.0)
