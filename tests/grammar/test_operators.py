"""The four operators: validity, the demonstrations stay in the language, each undoes the other."""

from __future__ import annotations

import math

import numpy as np
import pytest

from grammar.demos import read_demos
from grammar.earley import EarleyParser
from grammar.initial import initial_grammar
from grammar.operators import OperatorSettings
from grammar.operators.chunk import chunk, chunk_domain
from grammar.operators.insert import Insert, insert
from grammar.operators.merge import merge, merge_domain
from grammar.operators.split import Split, split
from grammar.proposal import ProposalDistribution
from grammar.structure import Structure, isomorphism, structure_problem
from grammar.text import parse_grammar

ENVS = "envs"


def structure(text: str) -> Structure:
    return Structure.from_grammar(parse_grammar(text))


def test_initial_grammar_is_fig_4a() -> None:
    demos = read_demos(f"{ENVS}/tictactoe/data/tictactoe.demos")
    grammar = initial_grammar(demos)
    assert [p.prob for p in grammar.productions_of("START")] == [0.25] * 4
    assert grammar.productions_of("DEMO1")[0].rhs == demos[0]
    uneven = initial_grammar([("a", "b"), ("a",), ("a", "b")])
    assert [p.prob for p in uneven.productions_of("START")] == pytest.approx([2 / 3, 1 / 3])
    assert uneven.productions_of("DEMO2")[0].rhs == ("a",)


# The toolbox walk (every valid move taken) reaches ambiguous grammars whose parse of the
# 40-primitive demonstrations takes most of its ~2 minutes.
@pytest.mark.parametrize("name", ["tictactoe", pytest.param("toolbox", marks=pytest.mark.slow)])
def test_random_walk_keeps_grammars_valid_and_demos_parseable(name: str) -> None:
    """Seed 3: 150 steps that take every valid proposal. Merge, chunk and insert never lose a
    demonstration; split may (the sampler then rejects it: likelihood 0)."""
    demos = read_demos(f"{ENVS}/{name}/data/{name}.demos")
    current = Structure.from_grammar(initial_grammar(demos))
    proposal = ProposalDistribution()
    rng = np.random.default_rng(3)
    seen_ops = set()
    for _ in range(150):
        move = proposal.sample(current, rng)
        if move.problem is not None:
            continue
        grammar = move.structure.to_grammar()  # validates: reachable, productive, no unit cycle
        assert grammar.start == "START"
        assert "START" in move.structure.rules
        parser = EarleyParser(grammar)
        parses = all(parser.parse(d).parse_count > 0 for d in set(demos))
        if move.operator != "split":
            assert parses, move.description
        assert math.isfinite(move.log_forward)
        if parses:
            current = move.structure
            seen_ops.add(move.operator)
    assert {"merge", "chunk", "insert"} <= seen_ops


def test_merge_and_split_undo_each_other() -> None:
    original = structure("START -> A x | B y\nA -> a\nB -> b | c")
    merged = merge(original, "A", "B", "M")
    assert merged.rules["M"] == (("a",), ("b",), ("c",))
    assert merged.rules["START"] == (("M", "x"), ("M", "y"))
    # Involved productions in order: START -> M x, START -> M y, M -> a, M -> b, M -> c.
    # Variant bit 0 of an own production picks its side, then one bit per occurrence.
    back = split(merged, "M", [(0,), (1,), (0,), (1,), (1,)], names=("A", "B"))
    assert back.rules == original.rules
    proposal = ProposalDistribution()
    assert proposal.log_probability("split", merged, original) > -math.inf
    assert proposal.log_probability("merge", original, merged) == pytest.approx(
        # eq. 10: merge, chunk (A x, B y); one pair. B occurs once: no split (the paper's
        # domain); inserting A -> a has no reverse (a chunk has length >= 2).
        math.log(1 / 2)
    )


def test_split_with_two_variants_undoes_a_collapsing_merge() -> None:
    original = structure("START -> A c | B c | d A\nA -> a\nB -> b")
    merged = merge(original, "A", "B", "M")
    assert merged.rules["START"] == (("M", "c"), ("d", "M"))  # START -> M c | M c collapsed
    # Involved: START -> M c (two variants kept), START -> d M, M -> a, M -> b.
    back = split(merged, "M", [(0, 1), (0,), (0,), (1,)], names=("A", "B"))
    assert back.rules == original.rules
    assert ProposalDistribution().log_probability("split", merged, original) > -math.inf
    # The paper's split (one variant per production) could never undo it.
    paper = ProposalDistribution(duplicate_probability=0.0)
    assert paper.log_probability("split", merged, original) == -math.inf


def test_chunk_and_insert_undo_each_other() -> None:
    original = structure("START -> a b c | x a b | A\nA -> a b c d")
    chunked = chunk(original, ("a", "b"), "N")
    assert chunked.rules == {
        "START": (("N", "c"), ("x", "N"), ("A",)),
        "A": (("N", "c", "d"),),
        "N": (("a", "b"),),
    }
    assert insert(chunked, "N").rules == original.rules
    proposal = ProposalDistribution()
    assert proposal.log_probability("insert", chunked, original) > -math.inf
    assert proposal.log_probability("chunk", original, chunked) > -math.inf


@pytest.mark.parametrize("domains", ["reversible", "paper"])
def test_start_is_never_merged_split_or_inserted(domains: str) -> None:
    settings = OperatorSettings(domains, min_occurrences=1)
    grammar = structure("START -> A A | B b | a b\nA -> a | b\nB -> c d")
    assert all("START" not in pair for pair in merge_domain(grammar))
    # START has three productions, A two and two occurrences, B one production used once.
    assert Split().domain(grammar, settings) == ("A",)
    assert Insert().domain(grammar, settings) == ("B",)
    assert Insert().domain(structure("START -> A b\nA -> a c"), settings) == ("A",)
    assert Insert().domain(structure("START -> a c"), settings) == ()


def test_chunk_domain() -> None:
    grammar = structure("START -> a b c | A\nA -> x y")
    # Subsequences of length >= 2; "x y" is A's only production (chunking it would only add a
    # unit chain), so it is left out.
    assert list(chunk_domain(grammar)) == [("a", "b"), ("a", "b", "c"), ("b", "c")]
    repeated = structure("START -> a b a b | b a c")
    assert list(chunk_domain(repeated, min_occurrences=2)) == [("a", "b"), ("b", "a")]
    # "a a" in "a a a" occurs once when replaced left to right.
    overlapping = structure("START -> a a a | b")
    assert ("a", "a") not in chunk_domain(overlapping, min_occurrences=2)


def test_merge_domain_continuity() -> None:
    # A ends in "x", B ends in "z"; both are followed by "f". Only (x, f) may follow.
    grammar = structure("START -> s A f | s B f g\nA -> a x\nB -> a z")
    follows = {("s", "a"), ("x", "f"), ("f", "g"), ("a", "x"), ("a", "z")}
    assert merge_domain(grammar, follows) == []
    assert merge_domain(grammar, follows | {("z", "f")}) == [("A", "B")]
    assert merge_domain(grammar, lambda a, b: True) == [("A", "B")]
    assert merge_domain(grammar) == [("A", "B")]


def test_canonical_key_ignores_names_and_detects_problems() -> None:
    first = structure("START -> A B\nA -> a | b\nB -> c A")
    second = structure("START -> Y X\nY -> b | a\nX -> c Y")
    assert first == second
    assert isomorphism(first, second) == {"START": "START", "A": "Y", "B": "X"}
    assert structure_problem(first) is None
    assert "alike" in str(structure_problem(structure("START -> A | B\nA -> a\nB -> a")))
    assert "unit-production cycle" in str(
        structure_problem(
            Structure("START", {"START": (("A",),), "A": (("B",), ("a",)), "B": (("A",),)})
        )
    )
    assert "unreachable" in str(
        structure_problem(Structure("START", {"START": (("a",),), "A": (("a",),)}))
    )
    assert "derives no terminal" in str(
        structure_problem(Structure("START", {"START": (("A",),), "A": (("a", "A"),)}))
    )
