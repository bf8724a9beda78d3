"""An operator defined outside grammar/ joins a proposal's table and a chain runs with it.

The throw-away pair here, lift and drop, turns a terminal into a preterminal (``N -> t``
replaces every ``t``) and back: a move none of the paper's four can make (chunks have length
>= 2, and an insert of ``N -> t`` has no reverse there).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

from grammar.errors import GrammarError
from grammar.induction import InductionSettings, induce
from grammar.mcmc import TemperatureSchedule
from grammar.operators import PAPER_OPERATORS, Move, Operator, OperatorSettings
from grammar.operators.base import DomainsOf
from grammar.operators.chunk import chunk
from grammar.operators.insert import insert
from grammar.proposal import ProposalDistribution, parse_operator_weights
from grammar.structure import Structure
from grammar.text import parse_grammar


def _terminals(structure: Structure) -> list[str]:
    seen = dict.fromkeys(s for rhss in structure.rules.values() for r in rhss for s in r)
    return [s for s in seen if s not in structure.rules]


def _lifted(structure: Structure, terminal: str) -> bool:
    """Whether ``terminal`` occurs only as the whole production of a one-production rule."""
    holders = [rhss for rhss in structure.rules.values() if any(terminal in r for r in rhss)]
    return len(holders) == 1 and holders[0] == ((terminal,),)


def _count(source: Structure, target: Structure, domain: tuple[Any, ...], apply: Any) -> float:
    return sum(apply(source, e).key == target.key for e in domain) / len(domain)


class Lift(Operator):
    name = "lift"
    reverse = "drop"

    def domain(self, structure: Structure, settings: OperatorSettings) -> tuple[Any, ...]:
        return tuple(t for t in _terminals(structure) if not _lifted(structure, t))

    def apply(self, structure: Structure, move: Move) -> Structure:
        return chunk(structure, (move.element,))

    def probability(
        self, source: Structure, target: Structure, settings: OperatorSettings, domains: DomainsOf
    ) -> float:
        return _count(source, target, domains(source)[self.name], lambda s, t: chunk(s, (t,)))


class Drop(Operator):
    name = "drop"
    reverse = "lift"

    def domain(self, structure: Structure, settings: OperatorSettings) -> tuple[Any, ...]:
        return tuple(
            lhs
            for lhs, rhss in structure.rules.items()
            if lhs != structure.start
            and len(rhss) == 1
            and len(rhss[0]) == 1
            and _lifted(structure, rhss[0][0])
            and rhss[0][0] in Lift().domain(insert(structure, lhs), settings)
        )

    def apply(self, structure: Structure, move: Move) -> Structure:
        return insert(structure, move.element)

    def probability(
        self, source: Structure, target: Structure, settings: OperatorSettings, domains: DomainsOf
    ) -> float:
        return _count(source, target, domains(source)[self.name], insert)


TABLE = (*PAPER_OPERATORS, Lift(), Drop())
DEMOS = [tuple(d.split()) for d in ["a b c", "a b d", "d a b c"]]


def test_a_chain_proposes_and_accepts_the_moves_of_an_operator_from_outside(
    tmp_path: Path,
) -> None:
    """Seed 4, 300 iterations at T = 1, lift and drop weighted 3 in InductionSettings' table:
    at least 20 of each are accepted (about 70 on this seed), each with a reverse."""
    settings = InductionSettings(
        operators=TABLE,
        operator_weights={"lift": 3.0, "drop": 3.0},
        iterations=300,
        seed=4,
        schedule=TemperatureSchedule(1.0, 1.0),
    )
    trace = tmp_path / "trace.jsonl"
    result = induce(DEMOS, settings, trace_path=trace)
    records = [json.loads(line) for line in trace.read_text().splitlines()[1:]]
    accepted = Counter(r["operator"] for r in records if r["accepted"])
    assert accepted["lift"] >= 20 and accepted["drop"] >= 20, accepted
    assert all(r["log_q_reverse"] is not None for r in records if r["accepted"])
    assert result.irreversible == 0
    lifted = [r["grammar"] for r in records if r["accepted"] and r["operator"] == "lift"]
    assert any(line.endswith("-> b [1.0]") for text in lifted for line in text.splitlines())


def test_the_reported_probability_of_an_outside_operator_matches_its_frequency(
    proposal_frequencies: Any,
) -> None:
    """Seed 0, 12,000 proposals: each grammar's frequency is within 4.5 binomial standard
    deviations (+0.002) of exp(log_forward), the mixture of eq. (10) included; lift and drop
    moves have a reverse."""
    source = Structure.from_grammar(parse_grammar("START -> A c | A b b | B\nA -> a b | x\nB -> y"))
    proposal = ProposalDistribution({"lift": 2.0}, operators=TABLE)
    assert proposal.domains(source)["lift"] == ("c", "b", "a", "x")
    assert proposal.domains(source)["drop"] == ("B",)
    counts = proposal_frequencies(proposal, source, 12_000, 0)
    assert counts["lift"] > 3_000 and counts["drop"] > 1_000, counts
    for name, element in [("lift", "c"), ("lift", "x"), ("drop", "B")]:
        operator = proposal.operator(name)
        target = operator.apply(source, Move(element))
        assert proposal.log_probability(operator.reverse, target, source) > -math.inf


def test_a_table_is_checked_and_names_its_operators() -> None:
    with pytest.raises(GrammarError, match="reverse 'drop' is not in the table"):
        ProposalDistribution(operators=(*PAPER_OPERATORS, Lift()))
    with pytest.raises(GrammarError, match="names an operator twice"):
        ProposalDistribution(operators=(*TABLE, Lift()))
    with pytest.raises(GrammarError, match="unknown operator 'lift'"):
        ProposalDistribution({"lift": 1.0})
    assert parse_operator_weights("lift=2", TABLE) == {
        "merge": 1.0,
        "split": 1.0,
        "chunk": 1.0,
        "insert": 1.0,
        "lift": 2.0,
        "drop": 1.0,
    }
    with pytest.raises(GrammarError, match="unknown operator 'lift'"):
        parse_operator_weights("lift=2")
    proposal = ProposalDistribution(operators=TABLE)
    assert [op.name for op in proposal.operators] == [op.name for op in TABLE]
    assert proposal.operator("drop").reverse == "lift"
