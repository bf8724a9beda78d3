"""The main job end to end (``make demo``): demonstrations -> ProMPs -> grammar -> policy."""

import pytest

from experiments.pipeline import run_main_job
from grammar.demos import read_demos
from grammar.earley import EarleyParser
from grammar.text import read_grammar


@pytest.mark.slow
def test_main_job_on_tictactoe_writes_its_files_and_the_policy_succeeds(tmp_path):
    lines: list[str] = []
    result = run_main_job(
        "tictactoe", tmp_path, seed=0, episodes=5, iterations=150, gif=False, log=lines.append
    )
    for path in (result.demos_path, result.library_path, result.grammar_path, result.trace_path):
        assert path.is_file() and path.stat().st_size > 0
    # The written grammar is the returned one, and it derives every recorded turn.
    assert read_grammar(result.grammar_path) == result.grammar
    parser = EarleyParser(result.grammar)
    demos = read_demos(result.demos_path)
    assert len(demos) == 16
    assert all(parser.parse(demo).parse_count > 0 for demo in demos)
    # Five seeded episodes in physics; the policy only chooses demonstrated turns.
    assert result.evaluation.successes >= 4
    assert any(line.startswith("[3/4]") for line in lines)
