"""Grammar priors p(G) (paper Section IV-A.2/3 and V), selectable by name.

All take the same hyper-parameters so that a trace can record every prior for every grammar:
``eta_rules`` (eta_calR, number of rules), ``eta_productions`` (eta_R, productions per rule) and
``eta_length`` (eta_r, symbols per production). A *rule* is a nonterminal with all its
productions, so the number of rules |calR| is the number of nonterminals, START included.
Poisson(k; eta) = eta^k e^-eta / k! with k >= 0 (no shift: a rule has at least one production
and a production at least one symbol, so k = 0 simply never occurs).

- ``grammar-poisson`` (:class:`GrammarPoissonPrior`, eqs. 7-9).
- ``grammar-poisson-product`` (:class:`GrammarPoissonProductPrior`): eq. 7 with the product of
  the per-rule terms in place of their average (not in the paper; see the class).
- ``mdl`` (:class:`MDLPrior`): uniform Dirichlet densities times ``2^-MDL``.
- ``poisson-mdl`` (:class:`PoissonMDLPrior`): as ``mdl`` with every production's description
  length extended by the log of a Poisson over its length (ref. [20]).
- ``avg-poisson`` (:class:`AveragePoissonPrior`): uniform Dirichlet densities times a Poisson
  over the average production length (ref. [11]).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from grammar.errors import GrammarError
from grammar.model import Grammar


def log_poisson(k: float, eta: float) -> float:
    """log Poisson(k; eta); for non-integer k the Gamma-function continuation
    ``k log eta - eta - lgamma(k + 1)`` (unnormalised over real k)."""
    if eta <= 0:
        raise GrammarError(f"a Poisson mean must be positive, got {eta}")
    return k * math.log(eta) - eta - math.lgamma(k + 1.0)


def log_uniform_dirichlet(grammar: Grammar) -> float:
    """Sum over nonterminals of the log density of a Dirichlet(1, ..., 1) over their
    probabilities: ``log (|R_A| - 1)!`` each (Section IV-A.2), whatever the probabilities."""
    return sum(math.lgamma(len(prods)) for prods in grammar.rules().values())


def description_length_bits(grammar: Grammar) -> float:
    """MDL(G_R) of Section IV-A.2: ``sum_r (1 + |r|) log2(|A| + |V|)`` bits."""
    bits = math.log2(len(grammar.terminals) + len(grammar.nonterminals))
    return sum((1 + len(p.rhs)) * bits for p in grammar.productions)


@dataclass(frozen=True, slots=True)
class GrammarPoissonPrior:
    """The paper's prior, eqs. (7)-(9):

    ``p(G) = Pois(|calR|; eta_rules) / |calR| * sum_A Pois(|R_A|; eta_productions)
    * sum_{r in R_A} rho_r Pois(|r|; eta_length)``.

    A probability mass (<= 1), so no weighting against the likelihood is needed.
    """

    eta_rules: float = 5.0
    eta_productions: float = 2.0
    eta_length: float = 3.0
    name = "grammar-poisson"

    def log_prob(self, grammar: Grammar) -> float:
        gammas = rule_terms(grammar, self.eta_productions, self.eta_length)
        total = math.fsum(gammas)
        if total <= 0.0:
            return -math.inf
        return log_poisson(len(gammas), self.eta_rules) - math.log(len(gammas)) + math.log(total)


def rule_terms(grammar: Grammar, eta_productions: float, eta_length: float) -> list[float]:
    """Eq. (8)-(9)'s per-rule term of every rule:
    ``Pois(|R_A|; eta_productions) * sum_{r in R_A} rho_r Pois(|r|; eta_length)``."""
    gammas = []
    for productions in grammar.rules().values():
        weighted = math.fsum(
            p.prob * math.exp(log_poisson(len(p.rhs), eta_length)) for p in productions
        )
        gammas.append(math.exp(log_poisson(len(productions), eta_productions)) * weighted)
    return gammas


@dataclass(frozen=True, slots=True)
class GrammarPoissonProductPrior:
    """Eq. (7) with a product over the rules instead of the average:

    ``p(G) = Pois(|calR|; eta_rules) * prod_A Pois(|R_A|; eta_productions)
    * sum_{r in R_A} rho_r Pois(|r|; eta_length)``.

    Under the paper's average, one rule that fits well outweighs many that fit badly: on the
    toolbox a grammar of one flat rule holding the three demonstrations beside short
    one-production chunks beats Fig. 8. Under the product every rule has to fit, and Fig. 8 wins.
    Not in the paper; a probability mass (<= 1) like eq. (7), but not normalised over grammars.
    """

    eta_rules: float = 5.0
    eta_productions: float = 2.0
    eta_length: float = 3.0
    name = "grammar-poisson-product"

    def log_prob(self, grammar: Grammar) -> float:
        gammas = rule_terms(grammar, self.eta_productions, self.eta_length)
        if min(gammas) <= 0.0:
            return -math.inf
        return log_poisson(len(gammas), self.eta_rules) + math.fsum(math.log(g) for g in gammas)


@dataclass(frozen=True, slots=True)
class MDLPrior:
    """``p(G) = prod_A Dir(rho_A; 1) * 2^-MDL(G_R)``: an exponential over the description length
    in bits with base 2 (the code-length reading: every bit halves the prior; an exponential
    density of rate ln 2 without its constant factor). ``eta_*`` are accepted and unused."""

    eta_rules: float = 5.0
    eta_productions: float = 2.0
    eta_length: float = 3.0
    name = "mdl"

    def log_prob(self, grammar: Grammar) -> float:
        return log_uniform_dirichlet(grammar) - math.log(2.0) * description_length_bits(grammar)


@dataclass(frozen=True, slots=True)
class PoissonMDLPrior:
    """``p(G) = prod_A Dir(rho_A; 1) * prod_r 2^-MDL(r) Pois(|r|; eta_length)``: the description
    length of each production extended by the log (base 2) of a Poisson over its length (ref. [20]),
    so that in bits the energy is ``sum_r MDL(r) - log2 Pois(|r|; eta_length)``."""

    eta_rules: float = 5.0
    eta_productions: float = 2.0
    eta_length: float = 3.0
    name = "poisson-mdl"

    def log_prob(self, grammar: Grammar) -> float:
        poisson = math.fsum(log_poisson(len(p.rhs), self.eta_length) for p in grammar.productions)
        return (
            log_uniform_dirichlet(grammar)
            - math.log(2.0) * description_length_bits(grammar)
            + poisson
        )


@dataclass(frozen=True, slots=True)
class AveragePoissonPrior:
    """``p(G) = prod_A Dir(rho_A; 1) * Pois(mean_r |r|; eta_length)`` (ref. [11]). The average
    is not an integer in general: the Poisson uses the Gamma-function continuation of
    :func:`log_poisson` (no rounding)."""

    eta_rules: float = 5.0
    eta_productions: float = 2.0
    eta_length: float = 3.0
    name = "avg-poisson"

    def log_prob(self, grammar: Grammar) -> float:
        lengths = [len(p.rhs) for p in grammar.productions]
        return log_uniform_dirichlet(grammar) + log_poisson(
            sum(lengths) / len(lengths), self.eta_length
        )


Prior = (
    GrammarPoissonPrior
    | GrammarPoissonProductPrior
    | MDLPrior
    | PoissonMDLPrior
    | AveragePoissonPrior
)

PRIORS: dict[str, Callable[..., Prior]] = {
    "grammar-poisson": GrammarPoissonPrior,
    "grammar-poisson-product": GrammarPoissonProductPrior,
    "mdl": MDLPrior,
    "poisson-mdl": PoissonMDLPrior,
    "avg-poisson": AveragePoissonPrior,
}


def make_prior(
    name: str, eta_rules: float = 5.0, eta_productions: float = 2.0, eta_length: float = 3.0
) -> Prior:
    """The prior registered under ``name``.

    Raises:
        GrammarError: an unknown name or a non-positive hyper-parameter.
    """
    if name not in PRIORS:
        raise GrammarError(f"unknown prior {name!r}; choose one of {', '.join(PRIORS)}")
    for label, value in (
        ("eta_rules", eta_rules),
        ("eta_productions", eta_productions),
        ("eta_length", eta_length),
    ):
        if not value > 0:
            raise GrammarError(f"prior {name}: {label} must be positive, got {value}")
    return PRIORS[name](eta_rules, eta_productions, eta_length)
