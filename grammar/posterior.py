"""The posterior log p(G|D) = log p(D|G) + log p(G) of a grammar structure (paper eqs. 2-4).

For every new structure the rule probabilities are re-estimated by inside-outside on the
demonstrations (Section IV-B), starting from uniform probabilities (so the result is a function
of the structure alone), and the likelihood of eq. (4) is evaluated under them: the product over
demonstrations (with multiplicity) of the average over parse trees (``average=True``, the
paper's choice) or of the plain inside probability (``average=False``). Scores are cached by the
structure's canonical key. A demonstration outside the language gives log p(D|G) = -inf.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.inside_outside import count_distinct, inside_outside, log_likelihood
from grammar.model import Grammar
from grammar.priors import PRIORS, Prior, make_prior
from grammar.structure import Structure

_CACHE_LIMIT = 50_000


@dataclass(frozen=True, slots=True)
class Score:
    """The posterior of one structure.

    Attributes:
        grammar: the structure with re-estimated probabilities (None if a demo has no parse).
        log_likelihood: log p(D|G).
        log_prior: log p(G) under the posterior's prior.
        log_posterior: their sum.
        log_priors: log p(G) under every registered prior (same hyper-parameters).
    """

    grammar: Grammar | None
    log_likelihood: float
    log_prior: float
    log_posterior: float
    log_priors: dict[str, float] = field(default_factory=dict)


class Posterior:
    """Scores grammar structures on fixed demonstrations.

    Args:
        demos: the demonstrations (duplicates count).
        prior: the prior used for the posterior.
        average: the paper's average over parse trees (True) or the plain inside probability.
        em_rounds: at most this many inside-outside rounds per structure.
        em_tolerance: stop EM once a round gains less log-likelihood than this.
    """

    def __init__(
        self,
        demos: Sequence[Sequence[str]],
        prior: Prior,
        average: bool = True,
        em_rounds: int = 50,
        em_tolerance: float = 1e-6,
    ) -> None:
        self.demos = [tuple(d) for d in demos]
        if not self.demos:
            raise GrammarError("no demonstrations")
        self.distinct = count_distinct(self.demos)
        self.prior = prior
        self.average = average
        self.em_rounds = em_rounds
        self.em_tolerance = em_tolerance
        self._other_priors = {
            name: make_prior(name, prior.eta_rules, prior.eta_productions, prior.eta_length)
            for name in PRIORS
        }
        self._cache: dict[Any, Score] = {}
        self.seconds = {"parse": 0.0, "reestimation": 0.0, "likelihood": 0.0, "prior": 0.0}
        self.evaluations = 0

    def score(self, structure: Structure) -> Score:
        """The posterior of ``structure`` (cached by its canonical key)."""
        found = self._cache.get(structure.key)
        if found is not None:
            return found
        if len(self._cache) > _CACHE_LIMIT:
            self._cache.clear()
        found = self.score_grammar(structure.to_grammar(), fit=True)
        self._cache[structure.key] = found
        return found

    def score_grammar(self, grammar: Grammar, fit: bool = True) -> Score:
        """The posterior of ``grammar``; with ``fit`` its probabilities are re-estimated first.

        A demonstration outside the language (or with a symbol that is not a terminal) gives
        ``log_likelihood = log_posterior = -inf``; the prior is still that of ``grammar``
        without ``fit``, and ``-inf`` (with ``grammar=None``) with ``fit``, since there are no
        re-estimated probabilities to score.
        """
        self.evaluations += 1
        clock = time.perf_counter()
        parser = EarleyParser(grammar)
        try:
            forests = {demo: parser.parse(demo) for demo in self.distinct}
        except GrammarError:
            forests = {}
        self.seconds["parse"] += time.perf_counter() - clock
        if not forests or any(f.parse_count == 0 for f in forests.values()):
            if fit:  # no probabilities to score a prior with
                return Score(
                    None, -math.inf, -math.inf, -math.inf, dict.fromkeys(PRIORS, -math.inf)
                )
            log_prior, priors = self._log_priors(grammar)
            return Score(grammar, -math.inf, log_prior, -math.inf, priors)
        if fit:
            clock = time.perf_counter()
            grammar = inside_outside(
                grammar, self.demos, self.em_rounds, self.em_tolerance, forests=forests
            ).grammar
            self.seconds["reestimation"] += time.perf_counter() - clock
        clock = time.perf_counter()
        log_like = log_likelihood(grammar, self.demos, average=self.average, forests=forests)
        self.seconds["likelihood"] += time.perf_counter() - clock
        log_prior, priors = self._log_priors(grammar)
        return Score(grammar, log_like, log_prior, log_like + log_prior, priors)

    def _log_priors(self, grammar: Grammar) -> tuple[float, dict[str, float]]:
        """log p(G) under the posterior's prior, and under every registered prior."""
        clock = time.perf_counter()
        priors = {name: prior.log_prob(grammar) for name, prior in self._other_priors.items()}
        log_prior = priors.get(self.prior.name)
        if log_prior is None or self.prior != self._other_priors[self.prior.name]:
            log_prior = self.prior.log_prob(grammar)
        self.seconds["prior"] += time.perf_counter() - clock
        return log_prior, priors
