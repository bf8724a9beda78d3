"""Smoke tests of ``mpgrammar bench parser | induction`` on tiny settings (no timings checked)."""

from __future__ import annotations

import pytest

from experiments.benchmarks import induction, parser
from grammar.demos import read_demos
from grammar.text import read_grammar


def test_parser_benchmark_rows() -> None:
    toolbox = read_grammar(parser.DATA / "toolbox_fig8.pcfg")
    demos = read_demos(parser.DATA / "toolbox.demos")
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
