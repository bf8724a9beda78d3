"""The generalisation grid: the nested draws, the pool, and the grid end to end on the symbolic
test envs (fast) and on the MuJoCo tasks (slow)."""

from __future__ import annotations

import csv
from dataclasses import replace

import pytest

from envs.registry import get_task
from experiments.studies.errors import StudyError
from experiments.studies.generalization.grid import (
    demonstration_agents,
    demonstration_pool,
    draw_demonstrations,
    generalization,
)
from experiments.studies.generalization.report import read_runs, write_generalization_report

AB, BA = ("a", "b"), ("b", "a")


def test_draws_are_nested_seeded_and_bounded():
    pool = [(str(i),) for i in range(16)]
    draws = draw_demonstrations(pool, (1, 4, 16), seed=3)
    assert draws[4][:1] == draws[1] and draws[16][:4] == draws[4]
    assert sorted(draws[16]) == sorted(pool)
    assert draws == draw_demonstrations(pool, (1, 4, 16), seed=3)
    assert draws[4] != draw_demonstrations(pool, (4,), seed=4)[4]
    with pytest.raises(StudyError, match="cannot draw 17 of 16"):
        draw_demonstrations(pool, (17,), seed=0)


def test_pool_is_the_scripted_demonstrations_or_the_file_and_names_a_shortfall():
    task = get_task("toolbox")
    assert demonstration_pool(task, 6) == tuple(task.demonstration_sequences(6))
    assert demonstration_pool(task, 2, [AB, BA, AB]) == (AB, BA, AB)  # a DEMOS file's, whole
    with pytest.raises(StudyError, match="holds 1"):
        demonstration_pool(task, 2, [AB])
    chooser = replace(task, demonstration_chooser="x:y")
    with pytest.raises(StudyError, match="mpgrammar demos toolbox"):
        demonstration_pool(chooser, 2)


def test_pool_of_a_task_choosing_per_situation_is_its_shipped_compare_pool():
    task = get_task("tictactoe-v1")
    shipped = task.compared_demonstrations().sequences
    assert len(shipped) == 16 and len(set(shipped)) > 1
    assert demonstration_pool(task, 16) == shipped
    with pytest.raises(StudyError, match="ships 16"):
        demonstration_pool(task, 17)


def test_the_demonstration_agents_are_those_built_without_env_training():
    assert demonstration_agents() == ("pcfg", "replay", "ngram", "ngram3", "alergia", "bc", "beam")


def test_non_demonstration_agents_are_refused(tmp_path):
    with pytest.raises(StudyError, match="not built from demonstrations"):
        generalization("tictactoe", agents=["ppo"], out_dir=tmp_path)


SYMBOLIC_TICTACTOE = replace(get_task("tictactoe"), env_id="MPGrammarTest/SymbolicTicTacToe-v0")


def _rows(path):
    with (path / "generalization.csv").open() as handle:
        return list(csv.DictReader(handle))


def test_grid_on_the_symbolic_tictactoe(tmp_path):
    result = generalization(
        "tictactoe",
        counts=(1, 4, 16),
        seeds=2,
        out_dir=tmp_path,
        agents=("pcfg", "replay", "ngram", "beam"),
        episodes=6,
        workers=1,
        task_spec=SYMBOLIC_TICTACTOE,
    )
    rows = _rows(tmp_path)
    assert len(rows) == len(result.rows) == 4 * 3 * 2 and not result.failures
    assert {"agent", "demos", "seed", "precision", "recall", "success", "episodes"} <= set(rows[0])
    language = set(get_task("tictactoe").language)
    for row in result.rows:
        assert 0.0 <= row["precision"] <= 1.0 + 1e-9 and 0.0 <= row["recall"] <= 1.0
        assert row["success_low"] <= row["success"] <= row["success_high"]
        outcomes = row["episode_successes"]  # per reset seed, for paired differences
        assert len(outcomes) == 6 and outcomes.count("1") == row["successes"]
        if row["agent"] == "replay":  # its language is the distinct demonstrations, all valid
            assert row["precision"] == pytest.approx(1.0)
            assert row["recall"] == row["distinct_demonstrations"] / len(language)
            assert row["success"] == 1.0  # it only replays valid turns
        assert row["language_method"] == "exact"
    # 16 scripted turns hold each of the 4 turns 4 times: every agent has seen them all
    assert all(r["recall"] == 1.0 for r in result.rows if r["demos"] == 16)
    for name in ("generalization.md", "generalization.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert "| pcfg | 16 | 2 |" in (tmp_path / "generalization.md").read_text()


def test_bc_language_is_sampled_from_its_rollouts(tmp_path):
    result = generalization(
        "tictactoe",
        counts=(4,),
        seeds=1,
        out_dir=tmp_path,
        agents=("bc",),
        episodes=5,
        workers=1,
        task_spec=SYMBOLIC_TICTACTOE,
    )
    (row,) = result.rows
    assert row["language_method"] == "rollouts (5 episodes)"
    assert row["support_size"] is None and row["episodes"] == 5
    # a valid turn succeeds; a success with a wasted primitive (home first) is not valid
    assert 0.0 <= row["precision"] <= row["success"]


def test_zero_episodes_measures_languages_only_and_omits_bc(tmp_path):
    result = generalization(
        "tictactoe",
        counts=(2,),
        seeds=1,
        out_dir=tmp_path,
        episodes=0,
        workers=1,
        task_spec=SYMBOLIC_TICTACTOE,
    )
    assert sorted(r["agent"] for r in result.rows) == [
        "alergia",
        "beam",
        "ngram",
        "ngram3",
        "pcfg",
        "replay",
    ]
    assert "bc" in result.omitted
    assert all(r["success"] is None for r in result.rows)
    assert "bc omitted" in (tmp_path / "generalization.md").read_text()


@pytest.mark.slow
def test_grid_in_physics_on_two_workers(tmp_path):
    result = generalization(
        "tictactoe", counts=(1, 2), seeds=1, out_dir=tmp_path, episodes=2, workers=2
    )
    assert len(result.rows) == 7 * 2 and not result.failures
    replay = [r for r in result.rows if r["agent"] == "replay"]
    assert all(r["successes"] >= 1 for r in replay)


def test_report_rebuilds_from_the_run_files_and_plots_rates_of_one(tmp_path):
    # 10/10 successes: Wilson's upper bound is 1 - 1e-16, below the rate, which once broke the
    # plot's error bars
    result = generalization(
        "tictactoe",
        counts=(16,),
        seeds=1,
        out_dir=tmp_path,
        agents=("replay",),
        episodes=10,
        workers=1,
        task_spec=SYMBOLIC_TICTACTOE,
    )
    rows = read_runs(tmp_path)
    assert [r["success"] for r in rows] == [1.0] == [r["success"] for r in result.rows]
    (tmp_path / "generalization.png").unlink()
    markdown = write_generalization_report(rows, tmp_path, "tictactoe", {})
    assert "| replay | 16 | 1 | 1.000 | 1.000 [1.00, 1.00] | 1.00 [0.72, 1.00] (10/10)" in markdown
    assert (tmp_path / "generalization.png").stat().st_size > 0


def test_an_unknown_prior_is_refused():
    with pytest.raises(StudyError, match="unknown prior 'nope'"):
        generalization("tictactoe", prior="nope", out_dir="unused", task_spec=SYMBOLIC_TICTACTOE)


def test_the_prior_reaches_the_pcfg_induction_and_its_row(tmp_path, monkeypatch):
    import agents.induction

    priors = []
    induce = agents.induction.induce

    def recording_induce(demos, settings, **kwargs):
        priors.append(settings.prior)
        return induce(demos, settings, **kwargs)

    monkeypatch.setattr(agents.induction, "induce", recording_induce)
    result = generalization(
        "tictactoe",
        counts=(2,),
        seeds=1,
        out_dir=tmp_path,
        agents=("pcfg", "replay"),
        episodes=0,
        workers=1,
        task_spec=SYMBOLIC_TICTACTOE,
        prior="mdl",
        induction_iterations=20,
    )
    assert priors == ["mdl"]  # one induction, the pcfg's
    assert {r["agent"]: r["prior"] for r in result.rows} == {"pcfg": "mdl", "replay": ""}
    assert {r["agent"]: r["prior"] for r in _rows(tmp_path)} == {"pcfg": "mdl", "replay": ""}


@pytest.mark.slow
def test_v1_grid_in_physics_pairs_the_agents_over_the_same_situations(tmp_path):
    from envs.tictactoe.logic import turn
    from experiments.studies.generalization.pair import paired_comparison

    pool = [
        turn("far", "cell4"),
        turn("near", "cell6"),
        turn("far", "cell6"),
        turn("near", "cell5"),
    ]
    result = generalization(
        "tictactoe-v1",
        counts=(4,),
        seeds=1,
        out_dir=tmp_path,
        agents=("pcfg", "replay"),
        episodes=3,
        demonstrations=pool,
        workers=1,
        prior="mdl",
    )
    assert not result.failures
    rows = {r["agent"]: r for r in result.rows}
    assert rows["pcfg"]["valid_sentences"] == 18 and rows["pcfg"]["prior"] == "mdl"
    assert rows["replay"]["recall"] == pytest.approx(4 / 18)
    assert rows["pcfg"]["precision"] == pytest.approx(1.0)
    (row,) = paired_comparison([rows["pcfg"]], [rows["replay"]])
    assert row["episodes"] == 3 and row["difference_low"] <= row["success_difference"]
