"""The operators of the grammar space (paper Section IV-B), one class per operator, and their table.

An operator is a subclass of :class:`~grammar.operators.base.Operator`, stateless, in a module of
its own (:mod:`~grammar.operators.merge`, :mod:`~grammar.operators.split`,
:mod:`~grammar.operators.chunk`, :mod:`~grammar.operators.insert`). It has:

- ``name`` and ``reverse``: its name and the name of the operator that undoes its moves (merge
  and split, chunk and insert; an operator may be its own reverse);
- ``domain(structure, settings)``: Omega_op, the elements it may be applied at, a tuple in a
  fixed order (a pair of names for merge, a nonterminal for split and insert, a sequence for
  chunk); its size enters eq. (10);
- ``moves(structure, element, settings)``: every complete :class:`~grammar.operators.base.Move`
  at one element, without randomness (one for most operators; split's variants for split);
- ``apply(structure, move)``: the move, deterministic; a new structure (never a mutation),
  possibly invalid (the proposal then treats it as rejected);
- ``sample(structure, domain, rng, settings)``: one move drawn from a ``numpy`` Generator (by
  default a uniform element of the domain); a move with a ``problem`` is a rejection;
- ``probability(source, target, settings, domains)``: q_op(target | source), the *total*
  probability with which ``sample`` yields a structure equal to ``target`` up to renaming,
  summed over every choice; ``domains(structure)`` gives the domains of any structure, cached
  by the proposal;
- ``describe(move)``: the move as the trace writes it (``merge(N1, N2)``).

:data:`PAPER_OPERATORS` is the table of the paper's four, in the order that fixes eq. (10)'s
mixture and the random stream. :class:`grammar.proposal.ProposalDistribution` (the mixture,
sampling, exact log probabilities, caches), ``parse_operator_weights`` and
:class:`grammar.settings.InductionSettings` take a table and iterate it; every operator's
reverse must be in the same table. To add an operator, write its module and pass
``operators=PAPER_OPERATORS + (Mine(), MyReverse())``; nothing in ``grammar/`` changes. A
search that enumerates a structure's neighbours deterministically walks the table::

    for operator in operators:
        for element in operator.domain(structure, settings):
            for move in operator.moves(structure, element, settings):
                neighbour = operator.apply(structure, move)

The domains come in two variants (:class:`~grammar.operators.base.OperatorSettings`
``domains``). ``paper`` (``--domains paper``) takes the paper's sets; the default
``reversible`` has the same merge, split and insert sets and differs in chunk (only what occurs
at least ``min_occurrences`` times, or a whole production of a rule with several). Both then keep
only the moves that have a reverse move (paper Fig. 2: every operator has a complementary one; a
move without one is always rejected by the Hastings ratio, so it would only waste the proposal),
and the default also leaves out merges and inserts to invalid grammars. Each operator's module
states its sets and filters.
"""

from __future__ import annotations

from grammar.operators.base import Move, Operator, OperatorSettings
from grammar.operators.chunk import Chunk
from grammar.operators.continuity import CanFollow
from grammar.operators.insert import Insert
from grammar.operators.merge import Merge
from grammar.operators.split import Split

__all__ = ["PAPER_OPERATORS", "CanFollow", "Move", "Operator", "OperatorSettings"]

PAPER_OPERATORS: tuple[Operator, ...] = (Merge(), Split(), Chunk(), Insert())
"""The paper's four operators, in the order of eq. (10)'s mixture."""
