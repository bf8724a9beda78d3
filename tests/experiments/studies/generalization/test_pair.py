"""Two agents of generalisation runs side by side: the paired comparison against hand-computed
values, and ``python -m experiments.studies.generalization.pair`` (table, plot, a bad DIR:AGENT
in one line with status 2) beside the symbolic test envs."""

from dataclasses import replace

import pytest

from agents.evaluation import paired_difference_interval
from envs.registry import get_task
from experiments.studies.errors import StudyError
from experiments.studies.generalization.grid import generalization
from experiments.studies.generalization.pair import (
    main,
    markdown_comparison,
    paired_comparison,
)

SYMBOLIC_TICTACTOE = replace(get_task("tictactoe"), env_id="MPGrammarTest/SymbolicTicTacToe-v0")


def test_pair_table_and_plot(tmp_path, capsys):
    run = tmp_path / "run"
    generalization(
        "tictactoe",
        counts=(1, 2),
        seeds=1,
        out_dir=run,
        agents=("replay", "ngram"),
        episodes=3,
        workers=1,
        task_spec=SYMBOLIC_TICTACTOE,
    )
    png = tmp_path / "both.png"
    argv = ["--first", f"{run}:ngram", "--second", f"{run}:replay", "--plot", str(png)]
    argv += ["--series", f"ngram (bigram)={run}:ngram+{run}:ngram", f"replay={run}:replay"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "| k | ngram recall | replay recall |" in out and "/3 |" in out
    assert png.stat().st_size > 0
    assert main(["--first", f"{run}:bc", "--second", f"{run}:replay"]) == 2
    assert capsys.readouterr().err.strip() == f"generalization.pair: no 'bc' rows in {run}/runs"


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
    with pytest.raises(StudyError, match="same situations"):
        paired_comparison(first, [second[0], _row("replay", 4, 1, 0.2, "10", 8)])
