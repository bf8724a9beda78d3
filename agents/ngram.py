"""The ``ngram`` baseline: a masked Markov chain of order n over primitives.

The demonstrations are padded with ``n - 1`` start symbols and one end symbol, and the chain's
transition probabilities ``P(next | previous n - 1 symbols)`` are the relative frequencies of
the padded demonstrations' n-grams (maximum likelihood, no smoothing: an n-gram never
demonstrated has probability 0; :class:`agents.demonstration_policy.PrefixCountModel` with
context length ``n - 1``). ``n = 2`` by default: the next primitive depends on the previous one
(or on the start). ``n = 1`` is the unigram model (no context at all).

Two agent kinds of ``agents.registry`` are this agent: ``ngram`` (order 2) and ``ngram3``
(order 3, the previous two primitives); both use this module's :func:`build`, which takes the
order from the kind's ``options``, and :func:`load`, which reads it from the saved agent. The
saved format is one for every order (``mpgrammar.ngram_agent`` v1: the demonstrations and
``agent.json`` with the order and the kind), so agents saved before ``ngram3`` existed load
unchanged.

Masks and the fallback are those of every :class:`agents.sequence_policy.SequencePolicy`: the
chain's distribution is restricted to the feasible primitives and renormalised; when none of its
continuations is feasible (or the context was never demonstrated) the agent chooses uniformly
among the feasible primitives, counts a fallback step, and the chain restarts from the start
symbols. A sentence the chain ends (all mass on the end symbol) while the episode goes on is
followed by a new one.

Its language: unlike replay's, it may hold sentences never demonstrated (a bigram chain over
the toolbox's three orders generates every sequence of items), and it is infinite when the chain
has a cycle. ``language(max_length)`` enumerates the sentences of at most ``max_length``
primitives exactly, each with its chain probability; the mass of longer ones is
``1 - sum(probabilities)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from agents.demonstration_policy import DemonstrationPolicy
from agents.errors import AgentError

DEFAULT_ORDER = 2


class NGramAgent(DemonstrationPolicy):
    """An order-``order`` Markov chain over primitives from the demonstrations.

    Args: those of :class:`agents.demonstration_policy.DemonstrationPolicy`, and
        order: n, >= 1: the chain conditions on the previous ``n - 1`` symbols.

    Raises:
        AgentError: ``order`` < 1, or see :func:`agents.demonstration_policy.demonstration_indices`.
    """

    default_kind = "ngram"
    format_name = "mpgrammar.ngram_agent"
    option_names = ("order",)

    def __init__(
        self,
        demonstrations: Sequence[Sequence[str]],
        primitive_names: Sequence[str],
        use_masks: bool = True,
        rng: np.random.Generator | None = None,
        kind: str | None = None,
        order: int = DEFAULT_ORDER,
    ) -> None:
        if not isinstance(order, int) or isinstance(order, bool) or order < 1:
            raise AgentError(f"n-gram order must be an integer >= 1, got {order!r}")
        self.order = order
        super().__init__(demonstrations, primitive_names, use_masks, rng, kind)

    def context_length(self) -> int | None:
        return self.order - 1


build_ngram = NGramAgent.build
"""``build_ngram(demonstrations, env, seed, **options)``: see :meth:`DemonstrationPolicy.build`."""

build = NGramAgent.build_for
"""The ``ngram`` and ``ngram3`` kinds' ``build(request) -> BuiltAgent`` (``agents.registry``):
the chain of the order in the request's kind's ``options``."""


def load(path: Path, rng: np.random.Generator | None = None) -> NGramAgent:
    """The ``ngram`` and ``ngram3`` kinds' loader (``agents.registry``): the saved order."""
    return NGramAgent.load(path, rng)
