"""The paper's experiments with its settings reach grammars at least as good as its own.

The experiments are the tasks' paper settings (``agents.induction.paper_experiment``), run by
``grammar.reproduce``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agents.induction import paper_experiment
from grammar.earley import EarleyParser
from grammar.model import Grammar
from grammar.reproduce import accepted_series, reproduce, summary
from grammar.structure import Structure
from grammar.text import parse_grammar, read_grammar

ENVS = Path(__file__).resolve().parents[2] / "envs"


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


def _follow(task: str) -> frozenset[tuple[str, str]]:
    from primitives.library import PrimitiveLibrary

    library = ENVS / task / "data" / "library.npz"
    return PrimitiveLibrary.load(library).follow_relation()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tictactoe_reaches_fig_4b(seed: int, tmp_path: Path) -> None:
    """One chain, 400 iterations, the paper's settings and continuity (issue 11)."""
    experiment = paper_experiment("tictactoe")
    run = reproduce(experiment, seed=seed, out_dir=tmp_path, can_follow=_follow("tictactoe"))
    assert run.result.log_posterior >= run.reference.log_posterior - 1e-9
    # Its language is exactly the four demonstrated turns (nothing longer than 12 either).
    assert language(run.grammar, 12) == set(run.demos)
    written = json.loads((tmp_path / "tictactoe.summary.json").read_text())
    assert written == summary(run)
    assert written["continuity_pairs"] == 9 and written["irreversible_proposals"] == 0
    assert written["iterations"] == 400 and written["chains"] == 1
    assert written["best_log_posterior"] == run.result.log_posterior
    assert written["paper_log_posterior"] == pytest.approx(-26.7928, abs=1e-4)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_toolbox_reaches_fig_8(seed: int, tmp_path: Path) -> None:
    experiment = paper_experiment("toolbox")
    run = reproduce(experiment, seed=seed, out_dir=tmp_path, can_follow=_follow("toolbox"))
    assert run.result.log_posterior >= run.reference.log_posterior
    assert run.result.irreversible == 0
    parser = EarleyParser(run.grammar)
    assert all(parser.parse(demo).parse_count > 0 for demo in run.demos)
    assert run.trace_path is not None and run.trace_path.exists()
    series = accepted_series(run.trace_path)
    assert len(series["index"]) == run.result.accepted + 1
    for key in ("posterior:grammar-poisson", "posterior:mdl", "likelihood"):
        assert sum(series[key]) == pytest.approx(1.0)


def test_the_paper_structure_is_recognised_up_to_renaming(tmp_path: Path) -> None:
    """Zero iterations: the best grammar is the initial one, not Fig. 4b; Fig. 4b with its
    nonterminals renamed is Fig. 4b."""
    experiment = paper_experiment("tictactoe")
    run = reproduce(experiment, iterations=0)
    assert not run.equals_paper_structure
    fig4b = read_grammar(experiment.reference_path)
    renamed = experiment.reference_path.read_text().replace("MOVE", "M0").replace("TO", "T")
    assert Structure.from_grammar(parse_grammar(renamed)) == Structure.from_grammar(fig4b)
