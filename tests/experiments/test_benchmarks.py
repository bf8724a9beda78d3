"""Smoke tests of ``mpgrammar bench parser | induction`` on tiny settings (no timings checked)."""

from __future__ import annotations

import numpy as np
import pytest

from agents.induction import paper_experiment
from experiments.benchmarks import induction, induction_memory, parser
from grammar.demos import read_demos
from grammar.text import read_grammar


def test_parser_benchmark_rows() -> None:
    experiment = paper_experiment("toolbox")
    toolbox = read_grammar(experiment.reference_path)
    demos = read_demos(experiment.demos_path)
    row = parser.compare("toolbox 1", toolbox, demos[0], repeats=1, nltk_repeats=1)
    assert row.note == "1 trees; Viterbi agrees" and row.ours_ms > 0 and row.baseline_ms > 0
    dense = parser.compare("dense 5", parser.dense_grammar(), tuple("abab"), 1, 1)
    # 5 bracketings of 4 leaves; S or A at the 2 inner nodes below the root and the 4 leaves.
    assert dense.note == "320 trees; Viterbi agrees"
    em = parser.em_row("EM round, toolbox", toolbox, demos, repeats=1)
    assert em.ours_ms > 0 and "inside_outside(max_rounds=1)" in em.note
    table = parser.format_table([row, dense, em])
    lines = table.splitlines()
    assert [line.split(" | ")[0] for line in lines if line.endswith("agrees |")] == [
        "| toolbox 1",
        "| dense 5",
    ]
    assert sum(line.startswith("| EM round") for line in lines) == 1


def test_parser_benchmark_next_rows() -> None:
    """The large-grammar rows on small grammars: the sparse and dense closures agree."""
    chain = parser.next_row("next, chain", parser.left_corner_chain(60), ("u3",), 1, 1)
    wide = parser.next_row("next, wide", parser.wide_grammar(60), ("t3",), 1, 1)
    assert chain.note.startswith("60 rules;") and chain.note.endswith("closure agrees")
    assert wide.note.startswith("61 rules;") and wide.note.endswith("closure agrees")
    assert chain.ours_ms > 0 and chain.baseline_ms > 0
    table = parser.format_table([chain, wide]).splitlines()
    assert [line.split(" | ")[0] for line in table if "closure agrees" in line] == [
        "| next, chain",
        "| next, wide",
    ]
    assert any("dense (I - P_L)^-1 alone" in line for line in table)


def test_induction_benchmark_tables() -> None:
    table = induction.length_table(iterations=2)
    assert [line.split(" | ")[1] for line in table.splitlines()[2:]] == ["10", "20", "40", "80"]
    table = induction.demos_count_table(iterations=2)
    rows = [line.split(" | ") for line in table.splitlines()[2:]]
    assert [row[1] for row in rows] == ["10", "100", "1000"] * 2
    assert all(int(row[2]) <= 4 for row in rows)  # the paper's grammars: 4 and 3 sentences


def test_env_benchmark_vector_envs_do_the_same_physics() -> None:
    """The speed-up compares equal work: one process and two, same seeds, same actions."""
    import gymnasium as gym

    from envs.vector import GroupedVectorEnv
    from experiments.benchmarks import envs as env_bench

    fns = [lambda: gym.make("MPGrammar/TicTacToeTurn-v0")] * 4
    work = []
    for make in (lambda: gym.vector.SyncVectorEnv(fns), lambda: GroupedVectorEnv(fns, 2)):
        vec = make()
        try:
            rate, physics = env_bench.vector_rate(vec, 3)
        finally:
            vec.close()
        assert rate > 0
        work.append(physics)
    vec = GroupedVectorEnv(fns, 2)
    try:
        work.append(env_bench.async_rate(vec, 3, batch_size=2)[1])
    finally:
        vec.close()
    assert work[0] == work[1] == work[2] > 4 * 100  # 12 primitives of 0-570 physics steps
    labels = [label for label, _, _ in env_bench.MODES]
    row = env_bench.Row(
        "X-v0", 8, 50.0, 350.0, 1.07, dict(zip(labels, (1.1, 1.8, 1.9), strict=True))
    )
    assert "| 1.10x | 1.80x | 1.90x |" in env_bench.format_table([row])


def test_induction_memory_table_runs_the_accepted_and_refuses_the_long() -> None:
    table = induction_memory.memory_table((10, 2000))
    rows = table.splitlines()[2:]
    assert rows[0].startswith("| 10 | 210 | accepted |")
    assert "refused by MPGRAMMAR_MAX_DEMO_LENGTH" in rows[1] and "not run" in rows[1]


@pytest.mark.slow
def test_object_offset_benchmark_rows() -> None:
    """One episode per offset on tic-tac-toe, from 8 demonstrations (a few seconds)."""
    from experiments.benchmarks import object_offset

    results = object_offset.measure("tictactoe", episodes=1, offsets_cm=(0, 6), n_demos=8)
    assert set(results) == {"v0", "contextual", "marginal"}
    assert all(len(counts) == 2 and set(counts) <= {0, 1} for counts in results.values())
    table = object_offset.format_table({"tictactoe": results}, 1, (0, 6))
    lines = table.splitlines()
    assert lines[0] == "| task | library | 0 cm | 6 cm |"
    assert len(lines) == 5 and lines[3].startswith("| tictactoe | contextual | ")


def test_ppo_benchmark_takes_the_best_round_and_its_ratio() -> None:
    from experiments.benchmarks.ppo import CONFIGS, Measurement, format_table

    # Config i steps 100 (1 + i) env steps in 10 s in round 0 and in 20 s in round 1.
    rows = [
        Measurement("MPGrammar/T-v0", label, r, 100 * (1 + i), 1000, 10.0 * (r + 1))
        for r in (1, 0)
        for i, (label, *_) in enumerate(CONFIGS)
    ]
    table = format_table(rows).splitlines()
    assert table[2].split("|")[3:8] == [" 10.0 ", " 1.00 ", " 100 ", " 1.00 ", " 10.0 / 5.0 "]
    assert table[4].split("|")[3:8] == [" 30.0 ", " 3.00 ", " 100 ", " 1.00 ", " 30.0 / 15.0 "]


@pytest.mark.slow
def test_ppo_benchmark_measures_training_through_each_backend() -> None:
    from experiments.benchmarks.ppo import measure

    for backend, n_envs, workers in (("dummy", 1, 1), ("grouped", 4, 2)):
        env_steps, physics_steps, seconds = measure(
            "MPGrammar/TicTacToeTurn-v0", backend, n_envs, workers, 128, seed=0
        )
        assert env_steps == 128 and physics_steps > 100 * 128 and seconds > 0


@pytest.mark.slow
def test_kitchen_benchmark_replays_the_same_physics() -> None:
    """One episode, one repeat: the replay ends where the step ended (else it raises)."""
    from experiments.benchmarks import kitchen

    row = kitchen.step_over_raw(episodes=1, repeats=1, n_tasks=1)
    assert row.successes == 1 and row.primitives == 5 and row.kitchen_steps > 5
    assert row.step_s > row.kitchen_s > 0 and row.raw_s > 0
    rate = kitchen.control_rate(40, repeats=1)
    assert rate.tracking_error_rad < 0.01
    table = kitchen.format_tables(row, [rate])
    assert table.count("\n| 40 | 80 ms |") == 1


@pytest.mark.slow
def test_situations_benchmark_counts_episodes_and_the_step_ratio_of_a_chooser_task() -> None:
    from experiments.benchmarks import envs as env_bench
    from experiments.benchmarks.situations import demonstrator_success, replay_success

    demonstrated = demonstrator_success("tictactoe-v1", 2, [5])
    replayed = replay_success("tictactoe-v1", 2, [5])
    for rate in (demonstrated, replayed):
        assert rate.episodes == 2 and rate.successes + sum(rate.failures.values()) == 2
        assert "Wilson" in str(rate)
    _, per_primitive, ratio = env_bench.step_over_raw("MPGrammar/TicTacToeTurn-v1", 6)
    assert per_primitive > 0 and np.isfinite(ratio) and ratio > 0


def test_ppo_bench_settings_share_one_rollout_among_the_envs():
    from experiments.benchmarks.ppo import settings_for

    env_id = "MPGrammar/ToolboxAssembly-v0"
    for settings, transitions in (("default", 128), ("tuned", 2048)):
        one, eight = settings_for(env_id, 1, settings), settings_for(env_id, 8, settings)
        assert one["n_steps"] == transitions == 8 * eight["n_steps"]
        assert {k: v for k, v in one.items() if k != "n_steps"} == {
            k: v for k, v in eight.items() if k != "n_steps"
        }
    assert settings_for(env_id, 1, "tuned")["learning_rate"] == 1e-3  # the toolbox's tuned rate
