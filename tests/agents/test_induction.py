"""The paper's settings: from a task's ``PaperSettings`` to the experiment and the agent's chain."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from agents.errors import AgentError
from agents.induction import paper_experiment, paper_settings
from envs.registry import paper_task_names
from grammar.demos import read_demos
from grammar.reproduce import MIN_OCCURRENCES, SCHEDULE, reproduce
from grammar.text import read_grammar

ENVS = Path(__file__).resolve().parents[2] / "envs"

# Section V of the paper: (eta_calR, eta_R, eta_r), eta_op, accepted grammars of 400.
PAPER = {
    "tictactoe": ((5, 2, 3), {"merge": 1, "split": 1, "chunk": 1, "insert": 1}, 324),
    "toolbox": ((9, 2, 2), {"merge": 1, "split": 1, "chunk": 2, "insert": 2}, 303),
}


def test_the_tasks_with_paper_settings_are_the_papers_two() -> None:
    assert paper_task_names() == ("tictactoe", "toolbox")


@pytest.mark.parametrize("task", sorted(PAPER))
def test_paper_experiment_has_the_papers_values_and_files(task: str) -> None:
    experiment = paper_experiment(task)
    (etas, weights, accepted) = PAPER[task]
    settings = experiment.settings
    assert experiment.name == task and experiment.paper_accepted == accepted
    assert (settings.eta_rules, settings.eta_productions, settings.eta_length) == etas
    assert dict(settings.operator_weights) == weights
    assert settings.prior == "grammar-poisson" and settings.iterations == 400
    assert settings.schedule == SCHEDULE and settings.min_occurrences == MIN_OCCURRENCES
    assert experiment.demos_path.parent == ENVS / task / "data"
    assert experiment.reference_path.parent == ENVS / task / "data"
    assert read_demos(experiment.demos_path) and read_grammar(experiment.reference_path)


@pytest.mark.parametrize("task", sorted(PAPER))
def test_paper_settings_is_one_chain_of_the_experiment(task: str) -> None:
    settings = paper_settings(task, seed=7, iterations=30, can_follow={("a", "b")})
    expected = paper_experiment(task).settings
    assert (settings.seed, settings.iterations, settings.chains) == (7, 30, 1)
    assert settings.can_follow == {("a", "b")}
    assert settings.operator_weights == expected.operator_weights
    assert settings.eta_rules == expected.eta_rules and settings.schedule == expected.schedule


@pytest.mark.parametrize("task", ["tictactoe-v1", "kitchen", "no-such-task"])
def test_a_task_without_paper_settings_has_no_paper_experiment(task: str) -> None:
    with pytest.raises(AgentError, match=f"no induction settings for task '{task}'"):
        paper_experiment(task)


@pytest.mark.parametrize("task", ["no-such-task", "kitchen-v1"])
def test_paper_settings_refuse_a_task_the_paper_did_not_run(task: str) -> None:
    with pytest.raises(AgentError, match=f"no induction settings for task '{task}'"):
        paper_settings(task, seed=0)


def test_a_task_takes_the_paper_settings_its_spec_names() -> None:
    # The kitchen (no paper settings of its own) names the toolbox's; the v1 tasks their v0's.
    assert paper_settings("kitchen", seed=3) == paper_settings("toolbox", seed=3)
    assert paper_settings("toolbox-v1", seed=3) == paper_settings("toolbox", seed=3)
    with pytest.raises(AgentError, match="no induction settings for task 'kitchen'"):
        paper_experiment("kitchen")


PAPER_TASK_INIT = """
from pathlib import Path

from envs.registry import PaperSettings, TaskSpec

TASKS = (
    TaskSpec(
        name="paperthrowaway",
        env_id="MPGrammar/PaperThrowaway-v0",
        env_entry_point="mpg_paperthrowaway.env:Env",
        folder=Path(__file__).parent,
        max_episode_steps=5,
        demonstrations=(("a", "b"), ("a", "b", "b")),
        paper=PaperSettings(
            demos_file="paper.demos",
            reference_file="paper.pcfg",
            eta_rules=2,
            eta_productions=2,
            eta_length=2,
            operator_weights={"merge": 1, "split": 1, "chunk": 1, "insert": 1},
            paper_accepted=1,
        ),
    ),
)
"""


def test_a_new_task_with_paper_settings_is_reproducible(tmp_path, monkeypatch) -> None:
    """A folder with ``PaperSettings`` and its two files: ``reproduce`` offers and runs it."""
    from envs import registry
    from experiments.cli import build_parser

    folder = tmp_path / "mpg_paperthrowaway"
    (folder / "data").mkdir(parents=True)
    (folder / "__init__.py").write_text(PAPER_TASK_INIT)
    (folder / "data" / "paper.demos").write_text("a b\na b b\n")
    (folder / "data" / "paper.pcfg").write_text("START -> a B [1.0]\nB -> b [0.5] | b B [0.5]\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_TASKS", dict(registry.tasks()))
    monkeypatch.setattr(registry, "TASK_PACKAGES", list(registry.TASK_PACKAGES))
    monkeypatch.setattr(registry, "register_envs", lambda specs=None: None)
    registry.register_task_package("mpg_paperthrowaway")
    assert registry.paper_task_names() == ("tictactoe", "toolbox", "paperthrowaway")
    assert build_parser().parse_args(["reproduce", "paperthrowaway"]).experiment == "paperthrowaway"
    run = reproduce(paper_experiment("paperthrowaway"), seed=0, iterations=20, out_dir=tmp_path)
    assert run.experiment.paper_accepted == 1 and run.result.iterations == 20
    assert run.demos == [("a", "b"), ("a", "b", "b")]
    assert (tmp_path / "paperthrowaway.summary.json").exists()


def test_a_later_version_of_a_task_takes_its_papers_induction_settings():
    from agents.induction import paper_settings

    assert paper_settings("tictactoe-v1", 3) == paper_settings("tictactoe", 3)
    assert paper_settings("toolbox-v1", 3) == paper_settings("toolbox", 3)
    assert paper_settings("kitchen", 3) == paper_settings("toolbox", 3)
    with pytest.raises(AgentError, match="no induction settings for task 'nothing-v1'"):
        paper_settings("nothing-v1", 0)


def test_a_prior_replaces_the_papers_and_an_unknown_one_is_refused():
    from agents.induction import paper_settings

    assert paper_settings("tictactoe-v1", 3).prior == "grammar-poisson"
    mdl = paper_settings("tictactoe-v1", 3, prior="mdl")
    assert mdl.prior == "mdl"
    assert replace(mdl, prior="grammar-poisson") == paper_settings("tictactoe-v1", 3)
    with pytest.raises(AgentError, match="unknown prior 'nope'"):
        paper_settings("tictactoe", 0, prior="nope")
