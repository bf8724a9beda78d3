"""The settings of an induction run and its result (shared by the MCMC and the beam search)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from grammar.errors import GrammarError
from grammar.mcmc import ChainResult, TemperatureSchedule
from grammar.model import Grammar
from grammar.operators import PAPER_OPERATORS, CanFollow, Operator
from grammar.posterior import Posterior
from grammar.priors import make_prior
from grammar.proposal import ProposalDistribution


@dataclass(frozen=True, slots=True)
class InductionSettings:
    """Everything that defines a run besides the demonstrations.

    Args:
        prior: a name of :data:`grammar.priors.PRIORS`.
        eta_rules: eta_calR, the desired number of rules.
        eta_productions: eta_R, the desired number of productions per rule.
        eta_length: eta_r, the desired production length.
        operator_weights: eta_op by operator name (missing operators get 1).
        iterations: proposals per chain.
        seed: the root seed.
        chains: independent chains.
        search: ``"mcmc"`` or ``"beam"``.
        schedule: the temperature schedule of eq. (15).
        average: the paper's average over parse trees in the likelihood (False: plain inside).
        can_follow: the merge continuity relation (a set of pairs or a picklable callable).
        beam_width: states kept per step of the beam search.
        min_occurrences: the default domains chunk only what occurs this often, or whole
            productions of rules with several (see :mod:`grammar.operators.chunk`).
        duplicate_probability: the probability that a split keeps two variants of a production.
        domains: ``"reversible"`` (default) or ``"paper"`` (see :mod:`grammar.operators`).
        distinct: reject grammars in which two nonterminals derive alike (not in the paper).
        operators: the MCMC's operator table (default: the paper's four; see
            :mod:`grammar.operators`); the beam search has moves of its own.

    Raises:
        GrammarError: an unknown search, fewer than 0 iterations, 1 chain, 1 beam state or
            1 occurrence, unknown domains, or bad operator weights (see
            :class:`ProposalDistribution`).
    """

    prior: str = "grammar-poisson"
    eta_rules: float = 5.0
    eta_productions: float = 2.0
    eta_length: float = 3.0
    operator_weights: Mapping[str, float] = field(default_factory=dict)
    iterations: int = 400
    seed: int = 0
    chains: int = 1
    search: str = "mcmc"
    schedule: TemperatureSchedule = field(default_factory=TemperatureSchedule)
    average: bool = True
    can_follow: CanFollow | None = None
    beam_width: int = 3
    min_occurrences: int = 2
    duplicate_probability: float = 0.25
    domains: str = "reversible"
    distinct: bool = True
    operators: tuple[Operator, ...] = PAPER_OPERATORS

    def __post_init__(self) -> None:
        if self.search not in ("mcmc", "beam"):
            raise GrammarError(f"unknown search {self.search!r} (mcmc or beam)")
        for label, value, least in (
            ("iterations", self.iterations, 0),
            ("chains", self.chains, 1),
            ("beam_width", self.beam_width, 1),
            ("min_occurrences", self.min_occurrences, 1),
        ):
            if value < least:
                raise GrammarError(f"{label} must be >= {least}, got {value}")
        # Checks the operator weights and the duplicate probability (before any worker starts).
        self.proposal()

    def proposal(self) -> ProposalDistribution:
        """The proposal distribution these settings define."""
        return ProposalDistribution(
            self.operator_weights,
            self.can_follow,
            self.duplicate_probability,
            self.min_occurrences,
            self.domains,
            self.distinct,
            self.operators,
        )


@dataclass(frozen=True, slots=True)
class InductionResult:
    """The best grammar and how it was found.

    Attributes:
        grammar: the best grammar (probabilities re-estimated; internal nonterminal names).
        log_posterior: its log posterior.
        accepted: accepted proposals of the chain that found it (beam: expanded states).
        irreversible: valid proposals of that chain without a reverse move (always rejected).
        iterations: iterations per chain (beam: the steps run, at most ``settings.iterations``).
        chains: the result of every chain (empty for beam search).
        seconds: timings of the chain that found the best grammar.
    """

    grammar: Grammar
    log_posterior: float
    accepted: int
    iterations: int
    chains: tuple[ChainResult, ...] = ()
    seconds: dict[str, float] = field(default_factory=dict)
    irreversible: int = 0


def make_posterior(demos: Sequence[Sequence[str]], settings: InductionSettings) -> Posterior:
    prior = make_prior(
        settings.prior, settings.eta_rules, settings.eta_productions, settings.eta_length
    )
    return Posterior(demos, prior, average=settings.average)
