"""The generalisation grid: exact language scores against hand-computed oracles, the nested draws,
and the grid end to end on the symbolic twins (fast) and on the MuJoCo tasks (slow)."""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from itertools import product

import pytest

from agents.errors import AgentError
from agents.generalization import (
    demonstration_agents,
    demonstration_pool,
    draw_demonstrations,
    generalization,
)
from agents.generalization_report import read_runs, write_generalization_report
from agents.language import (
    bounded_support,
    score_model_language,
    score_rollouts,
    sentence_probability,
)
from agents.ngram import NGramAgent
from agents.replay import ReplayAgent
from envs.registry import get_task

NAMES = ("a", "b", "c")
AB, BA = ("a", "b"), ("b", "a")


def test_replay_language_is_the_distinct_demonstrations():
    model = ReplayAgent([AB, AB, BA], NAMES).model
    score = score_model_language(model, {AB, BA, ("a", "a")})
    assert score.precision == pytest.approx(1.0)
    assert score.recall == pytest.approx(2 / 3)
    assert (score.support_size, score.support_precision) == (2, 1.0)
    # the mass is the demonstrations' frequencies
    assert sentence_probability(model, AB) == pytest.approx(2 / 3)
    assert sentence_probability(model, ("a", "a")) == 0.0


def test_bigram_mass_outside_the_valid_language_is_counted_exactly():
    # bigram over {ab, ba}: P(a|start) = P(b|start) = 1/2, P(b|a) = P(end|a) = 1/2, likewise
    # after b; so P(ab) = P(ba) = 1/8, and the chain's language (a, b alternating) is infinite.
    model = NGramAgent([AB, BA], NAMES).model
    score = score_model_language(model, {AB, BA})
    assert score.precision == pytest.approx(2 / 8)
    assert score.recall == 1.0
    assert score.support_size is None and score.support_precision is None
    assert bounded_support(model, 10) is None


def test_sentence_probability_agrees_with_the_enumerated_language():
    # an order-3 chain over three demonstrations: finite, so language() lists every sentence
    model = NGramAgent([("a", "b", "c"), ("a", "c"), ("b", "c")], NAMES, order=3).model
    language = model.language(6)
    assert math.isclose(sum(language.values()), 1.0)
    for sentence in product(NAMES, repeat=2):
        assert sentence_probability(model, sentence) == pytest.approx(language.get(sentence, 0))
    assert sentence_probability(model, ("a", "b", "c")) == pytest.approx(language[("a", "b", "c")])
    assert bounded_support(model, 3) == set(language)


def test_rollout_scores_count_prefixes_only_when_the_episode_succeeded():
    valid = {("x", "y", "home"), ("y", "x", "home")}
    sequences = [("x", "y"), ("x", "y"), ("y", "x", "home"), ("x", "x")]
    score = score_rollouts(sequences, [True, False, False, False], valid)
    assert score.precision == pytest.approx(2 / 4)  # the successful prefix and the full sentence
    assert score.recall == 1.0
    assert score.method == "rollouts (4 episodes)"
    with pytest.raises(AgentError):
        score_rollouts([], [], valid)


def test_draws_are_nested_seeded_and_bounded():
    pool = [(str(i),) for i in range(16)]
    draws = draw_demonstrations(pool, (1, 4, 16), seed=3)
    assert draws[4][:1] == draws[1] and draws[16][:4] == draws[4]
    assert sorted(draws[16]) == sorted(pool)
    assert draws == draw_demonstrations(pool, (1, 4, 16), seed=3)
    assert draws[4] != draw_demonstrations(pool, (4,), seed=4)[4]
    with pytest.raises(AgentError, match="cannot draw 17 of 16"):
        draw_demonstrations(pool, (17,), seed=0)


def test_pool_is_the_scripted_demonstrations_or_the_file_and_names_a_shortfall():
    task = get_task("toolbox")
    assert demonstration_pool(task, 6) == tuple(task.demonstration_sequences(6))
    assert demonstration_pool(task, 2, [AB, BA, AB]) == (AB, BA, AB)  # a DEMOS file's, whole
    with pytest.raises(AgentError, match="holds 1"):
        demonstration_pool(task, 2, [AB])
    chooser = replace(task, demonstration_chooser="x:y")
    with pytest.raises(AgentError, match="mpgrammar demos toolbox"):
        demonstration_pool(chooser, 2)


def test_pool_of_a_task_choosing_per_situation_is_its_shipped_compare_pool():
    task = get_task("tictactoe-v1")
    shipped = task.compared_demonstrations().sequences
    assert len(shipped) == 16 and len(set(shipped)) > 1
    assert demonstration_pool(task, 16) == shipped
    with pytest.raises(AgentError, match="ships 16"):
        demonstration_pool(task, 17)


def test_the_demonstration_agents_are_those_built_without_env_training():
    assert demonstration_agents() == ("pcfg", "replay", "ngram", "ngram3", "alergia", "bc", "beam")


def test_non_demonstration_agents_are_refused(tmp_path):
    with pytest.raises(AgentError, match="not built from demonstrations"):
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
    with pytest.raises(AgentError, match="unknown prior 'nope'"):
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


def _row(agent, demos, seed, recall, outcomes="", eval_seed=0, precision=1.0):
    return {
        "agent": agent,
        "demos": demos,
        "seed": seed,
        "recall": recall,
        "precision": precision,
        "episodes": len(outcomes),
        "episode_successes": outcomes,
        "eval_seed": eval_seed,
    }


def test_paired_comparison_pairs_the_episodes_of_each_seed():
    from agents.evaluation import paired_difference_interval
    from agents.generalization_report import markdown_comparison, paired_comparison

    first = [_row("pcfg", 4, 0, 0.4, "1101", 7), _row("pcfg", 4, 1, 0.3, "11", 9, 0.9)]
    second = [_row("replay", 4, 0, 0.2, "1001", 7), _row("replay", 4, 1, 0.2, "10", 9)]
    (row,) = paired_comparison(first, second)
    assert row["recall_ratio"] == pytest.approx(0.35 / 0.2)
    assert (row["recall_ratio_min"], row["recall_ratio_max"]) == pytest.approx((1.5, 2.0))
    assert row["precision_first_min"] == 0.9 and row["episodes"] == 6
    expected = paired_difference_interval(
        [c == "1" for c in "110111"], [c == "1" for c in "100110"]
    )
    assert (row["success_difference"], row["difference_low"], row["difference_high"]) == expected
    assert "| 4 | 0.350 | 0.200 | 1.75 [1.50, 2.00] (yes) | 0.950 (0.900) | 5/6 | 3/6 |" in (
        markdown_comparison([row], "pcfg", "replay")
    )
    # languages from one run, physics from another with fewer seeds
    (row,) = paired_comparison(first, second, first[:1], second[:1])
    assert row["seeds"] == 2 and row["physics_seeds"] == 1 and row["episodes"] == 4
    # different situations do not pair
    with pytest.raises(AgentError, match="same situations"):
        paired_comparison(first, [second[0], _row("replay", 4, 1, 0.2, "10", 8)])


@pytest.mark.slow
def test_v1_grid_in_physics_pairs_the_agents_over_the_same_situations(tmp_path):
    from agents.generalization_report import paired_comparison
    from envs.tictactoe.logic import turn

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
