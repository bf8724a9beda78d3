"""``python -m experiments.generalization_pair``: two agents of a run side by side, runs in one
plot, a bad DIR:AGENT in one line with status 2 (here, beside the symbolic test envs)."""

from dataclasses import replace

from agents.generalization import generalization
from envs.registry import get_task
from experiments.generalization_pair import main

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
    assert capsys.readouterr().err.strip() == f"generalization_pair: no 'bc' rows in {run}/runs"
