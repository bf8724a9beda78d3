"""The posterior: eq. (4) average over parse trees vs plain inside, re-estimation, caching."""

from __future__ import annotations

import math

import pytest

from grammar.posterior import Posterior
from grammar.priors import make_prior
from grammar.structure import Structure
from grammar.text import parse_grammar

AMBIGUOUS = Structure.from_grammar(parse_grammar("START -> A b | a B\nA -> a\nB -> b"))


@pytest.mark.parametrize(("average", "expected"), [(True, math.log(0.5)), (False, 0.0)])
def test_likelihood_average_over_parse_trees(average: bool, expected: float) -> None:
    # "a b" has two parse trees; EM gives each START production 1/2, so the inside probability
    # is 1 and the paper's average over the two trees is 1/2 (per demonstration).
    posterior = Posterior([("a", "b"), ("a", "b")], make_prior("mdl"), average=average)
    score = posterior.score(AMBIGUOUS)
    assert score.log_likelihood == pytest.approx(2 * expected)
    assert score.grammar is not None
    assert [p.prob for p in score.grammar.productions_of("START")] == pytest.approx([0.5, 0.5])
    assert score.log_posterior == pytest.approx(score.log_likelihood + score.log_prior)
    assert score.log_prior == pytest.approx(make_prior("mdl").log_prob(score.grammar))


def test_reestimation_uses_demo_frequencies_and_scores_are_cached() -> None:
    demos = [("a",), ("a",), ("a",), ("b",)]
    posterior = Posterior(demos, make_prior("grammar-poisson"))
    structure = Structure.from_grammar(parse_grammar("START -> a | b"))
    score = posterior.score(structure)
    assert score.grammar is not None
    assert [p.prob for p in score.grammar.productions] == pytest.approx([0.75, 0.25])
    assert score.log_likelihood == pytest.approx(3 * math.log(0.75) + math.log(0.25))
    renamed = Structure.from_grammar(parse_grammar("START -> b | a"))
    assert posterior.score(renamed) is score
    assert set(score.log_priors) == {
        "grammar-poisson",
        "grammar-poisson-product",
        "mdl",
        "poisson-mdl",
        "avg-poisson",
    }


def test_a_demonstration_outside_the_language_scores_minus_infinity() -> None:
    posterior = Posterior([("a",), ("c",)], make_prior("grammar-poisson"))
    score = posterior.score(Structure.from_grammar(parse_grammar("START -> a | b")))
    assert score.grammar is None and score.log_posterior == -math.inf


def test_without_fit_a_grammar_outside_the_language_keeps_its_prior() -> None:
    grammar = parse_grammar("START -> a [0.25] | b [0.75]")
    prior = make_prior("grammar-poisson")
    posterior = Posterior([("a",), ("a", "b")], prior)
    score = posterior.score_grammar(grammar, fit=False)
    assert score.log_likelihood == -math.inf and score.log_posterior == -math.inf
    assert score.log_prior == prior.log_prob(grammar) and math.isfinite(score.log_prior)
    assert score.log_priors["mdl"] == make_prior("mdl").log_prob(grammar)
    fitted = posterior.score_grammar(grammar, fit=True)
    assert fitted.grammar is None and fitted.log_prior == -math.inf
