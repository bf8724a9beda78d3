"""Each prior computed by hand on small grammars."""

from __future__ import annotations

import math

import pytest

from grammar.errors import GrammarError
from grammar.priors import PRIORS, log_poisson, make_prior
from grammar.text import parse_grammar

FIG4B = parse_grammar(
    """
    START -> MOVE [1.0]
    MOVE  -> pick_near TO [0.4] | pick_far TO [0.6]
    TO    -> LEFT home [0.47] | RIGHT home [0.53]
    LEFT  -> close place_left open [1.0]
    RIGHT -> close place_right open [1.0]
    """
)
MIXED = parse_grammar(
    """
    START -> A b | A | b b b b [0.2]
    A -> a [0.25] | a b [0.75]
    """
)


def pois(k: int, eta: float) -> float:
    return eta**k * math.exp(-eta) / math.factorial(k)


def test_grammar_poisson_fig4b_by_hand() -> None:
    # Eq. (7): Pois(|R| = 5; 5) / 5 times the sum over the five rules of eq. (8).
    gammas = [
        pois(1, 2) * (1.0 * pois(1, 3)),  # START -> MOVE
        pois(2, 2) * (0.4 * pois(2, 3) + 0.6 * pois(2, 3)),  # MOVE
        pois(2, 2) * (0.47 * pois(2, 3) + 0.53 * pois(2, 3)),  # TO
        pois(1, 2) * pois(3, 3),  # LEFT
        pois(1, 2) * pois(3, 3),  # RIGHT
    ]
    expected = math.log(pois(5, 5) / 5 * sum(gammas))
    assert make_prior("grammar-poisson", 5, 2, 3).log_prob(FIG4B) == pytest.approx(expected)


def test_grammar_poisson_weights_by_probability() -> None:
    # START has 3 productions (lengths 2, 1, 4; probabilities 0.4, 0.4, 0.2); A has 2.
    start = pois(3, 2) * (0.4 * pois(2, 3) + 0.4 * pois(1, 3) + 0.2 * pois(4, 3))
    rule_a = pois(2, 2) * (0.25 * pois(1, 3) + 0.75 * pois(2, 3))
    expected = math.log(pois(2, 5) / 2 * (start + rule_a))
    assert make_prior("grammar-poisson", 5, 2, 3).log_prob(MIXED) == pytest.approx(expected)
    # It is a probability mass: at most 1.
    assert make_prior("grammar-poisson", 5, 2, 3).log_prob(MIXED) <= 0.0


def test_grammar_poisson_product_by_hand() -> None:
    # Pois(|R| = 5; 5) times the product (not the average) of the five rule terms of eq. (8).
    gammas = [
        pois(1, 2) * pois(1, 3),
        pois(2, 2) * pois(2, 3),
        pois(2, 2) * pois(2, 3),
        pois(1, 2) * pois(3, 3),
        pois(1, 2) * pois(3, 3),
    ]
    expected = math.log(pois(5, 5) * math.prod(gammas))
    prior = make_prior("grammar-poisson-product", 5, 2, 3)
    assert prior.log_prob(FIG4B) == pytest.approx(expected)
    start = pois(3, 2) * (0.4 * pois(2, 3) + 0.4 * pois(1, 3) + 0.2 * pois(4, 3))
    rule_a = pois(2, 2) * (0.25 * pois(1, 3) + 0.75 * pois(2, 3))
    assert prior.log_prob(MIXED) == pytest.approx(math.log(pois(2, 5) * start * rule_a))
    # One rule: the product and the average agree.
    single = parse_grammar("START -> a b c")
    assert prior.log_prob(single) == pytest.approx(
        make_prior("grammar-poisson", 5, 2, 3).log_prob(single)
    )


def test_mdl_by_hand() -> None:
    # 7 terminals + 5 nonterminals; (1 + |r|) summed over productions = 2+3+3+3+3+4+4 = 22.
    # Every rule has <= 2 productions: Dirichlet densities 0! or 1! = 1.
    expected = -22 * math.log2(12) * math.log(2)
    assert make_prior("mdl").log_prob(FIG4B) == pytest.approx(expected)
    # MIXED: terminals a, b; nonterminals START, A -> log2(4) = 2 bits per symbol;
    # (1+2)+(1+1)+(1+4)+(1+1)+(1+2) = 15 symbols; Dirichlet: START 3 productions -> 2! = 2, A -> 1.
    expected = math.log(2) - 15 * 2 * math.log(2)
    assert make_prior("mdl").log_prob(MIXED) == pytest.approx(expected)


def test_poisson_mdl_by_hand() -> None:
    lengths = [2, 1, 4, 1, 2]
    expected = math.log(2) - 15 * 2 * math.log(2) + sum(math.log(pois(k, 3)) for k in lengths)
    assert make_prior("poisson-mdl", eta_length=3).log_prob(MIXED) == pytest.approx(expected)


def test_avg_poisson_by_hand_and_gamma_continuation() -> None:
    # MIXED: average length (2+1+4+1+2)/5 = 2, an integer: the plain Poisson pmf.
    expected = math.log(2) + math.log(pois(2, 3))
    assert make_prior("avg-poisson", eta_length=3).log_prob(MIXED) == pytest.approx(expected)
    # FIG4B: average (1+2+2+2+2+3+3)/7 = 15/7 is not an integer: eta^x e^-eta / Gamma(x + 1).
    x = 15 / 7
    expected = math.log(3**x * math.exp(-3) / math.gamma(x + 1))
    assert make_prior("avg-poisson", eta_length=3).log_prob(FIG4B) == pytest.approx(expected)


def test_log_poisson_continuation_matches_pmf_at_integers() -> None:
    for k in range(8):
        assert log_poisson(k, 2.5) == pytest.approx(math.log(pois(k, 2.5)))
    # Between integers it interpolates smoothly (no rounding).
    assert log_poisson(2.5, 3) != log_poisson(2, 3)
    assert log_poisson(2.5, 3) != log_poisson(3, 3)


def test_registry_and_errors() -> None:
    assert set(PRIORS) == {
        "grammar-poisson",
        "grammar-poisson-product",
        "mdl",
        "poisson-mdl",
        "avg-poisson",
    }
    assert all(math.isfinite(make_prior(name, 5, 2, 3).log_prob(FIG4B)) for name in PRIORS)
    with pytest.raises(GrammarError, match="unknown prior"):
        make_prior("nope")
    with pytest.raises(GrammarError, match="eta_rules"):
        make_prior("mdl", eta_rules=0)
