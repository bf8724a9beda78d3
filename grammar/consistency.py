"""Consistency of a PCFG: the probability that a derivation terminates (Booth & Thompson 1973).

A PCFG is *consistent* when its finite sentences carry all the probability. Otherwise some of
it sits on infinite derivations: ``S -> S S [0.6] | a [0.4]`` terminates with probability
2/3 only. The termination probabilities ``q`` are the least fixed point of

    q_A = sum over A -> X1 ... Xk of p(A -> X1 ... Xk) * q_X1 * ... * q_Xk,   q_terminal = 1,

(for ``S -> S S [p] | a [1 - p]``: ``q = min(1, (1 - p) / p)``). It is computed per strongly
connected component of the "uses" graph, children first: a component without recursion by
the formula, a recursive one by Newton's method from 0, which rises monotonically to the least
fixed point (decomposed Newton: Etessami & Yannakakis 2009; Esparza, Kiefer & Luttenberger
2010), quadratically, or linearly (one bit per step) when the component is critical. Only
recursive grammars need any iteration; the paper's grammars have none.

Conventions: each nonterminal's probabilities are normalised first (the model accepts sums
within 1e-6 of 1, and a critical grammar 1e-6 short of 1 would otherwise lose 1e-3 of its
mass); a termination probability within ``TOLERANCE`` (1e-6) of 1 counts as 1.

Conditioning on termination gives a consistent grammar with the same distribution over finite
sentences, renormalised (:func:`conditioned_on_termination`): ``p'(A -> X1 ... Xk) =
p(A -> X1 ... Xk) q_X1 ... q_Xk / q_A``. The engine reports distributions over sentences under
it (``next``, prefix probabilities, ``sample_many``), and warns
(:class:`InconsistentGrammarWarning`); inside probabilities of given sequences are unaffected.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from grammar.errors import GrammarError
from grammar.model import Grammar, Production
from grammar.rule_graph import productive, strongly_connected_components

#: A termination probability within this of 1 counts as 1: the slack the model allows on a
#: nonterminal's probability sum. (Newton on a critical component, where ``q = 1`` is a double
#: root, resolves ``q`` to about the square root of the machine epsilon, 1e-8.)
TOLERANCE = 1e-6
#: Newton steps at most per component (a critical component gains one bit per step).
MAX_NEWTON_STEPS = 200
#: Components with more nonterminals than this are solved with sparse linear algebra.
DENSE_LIMIT = 200


class InconsistentGrammarWarning(UserWarning):
    """The grammar's finite sentences carry less than all the probability."""


def termination_probabilities(grammar: Grammar) -> dict[str, float]:
    """The probability that a derivation from each nonterminal terminates.

    Returns:
        nonterminal -> its termination probability in [0, 1] (the least fixed point above).
    """
    nonterminals = grammar.nonterminals
    code = {s: i for i, s in enumerate(nonterminals)}
    rules = grammar.rules()
    uses = [list({code[s] for p in prods for s in p.rhs if s in code}) for prods in rules.values()]
    if not _has_cycle(uses):  # no recursion: every derivation is finite
        return dict.fromkeys(nonterminals, 1.0)
    # Nonterminals that derive no terminal string through productions of probability > 0
    # terminate with probability 0; dropping them first keeps Newton's systems regular.
    positive = {lhs: [p.rhs for p in prods if p.prob > 0.0] for lhs, prods in rules.items()}
    alive = productive(positive)
    # Per nonterminal: (normalised probability, nonterminal children) of its usable productions.
    expansions: list[list[tuple[float, tuple[int, ...]]]] = []
    for lhs, prods in rules.items():
        total = math.fsum(p.prob for p in prods)
        usable = []
        if lhs in alive:
            for p in prods:
                children = tuple(code[s] for s in p.rhs if s in code)
                if p.prob > 0.0 and all(nonterminals[c] in alive for c in children):
                    usable.append((p.prob / total, children))
        expansions.append(usable)
    successors = [sorted({c for _, children in usable for c in children}) for usable in expansions]
    q = [0.0] * len(nonterminals)
    for component in strongly_connected_components(successors):
        if len(component) == 1 and component[0] not in successors[component[0]]:
            (z,) = component
            value = math.fsum(
                prob * math.prod(q[c] for c in children) for prob, children in expansions[z]
            )
            q[z] = 1.0 if value > 1.0 - TOLERANCE else value
        else:
            for z, value in zip(component, _newton(component, expansions, q), strict=True):
                q[z] = value
    return {s: q[i] for i, s in enumerate(nonterminals)}


def conditioned_on_termination(
    grammar: Grammar, termination: Mapping[str, float] | None = None, warn: bool = True
) -> Grammar:
    """The consistent grammar whose sentence distribution is ``grammar``'s given that the
    derivation terminates; ``grammar`` itself when it is consistent everywhere.

    Args:
        grammar: the PCFG.
        termination: its :func:`termination_probabilities`, when already computed.
        warn: issue an :class:`InconsistentGrammarWarning` when the start symbol terminates
            with probability < 1.

    Raises:
        GrammarError: the start symbol terminates with probability 0 (no finite sentence has
            probability > 0), so there is nothing to condition on.
    """
    q = termination_probabilities(grammar) if termination is None else termination
    if all(value == 1.0 for value in q.values()):
        return grammar
    start = q[grammar.start]
    if start == 0.0:
        raise GrammarError(
            f"the start symbol {grammar.start} derives no finite sentence of probability > 0"
        )
    if warn and start < 1.0:
        warnings.warn(
            f"inconsistent grammar: its finite sentences carry probability {start:.6g} of 1 "
            "(the rest is on infinite derivations); sentence distributions are conditioned on "
            "the sentence being finite",
            InconsistentGrammarWarning,
            stacklevel=2,
        )
    productions: list[Production] = []
    for lhs, prods in grammar.rules().items():
        total = math.fsum(p.prob for p in prods)
        if q[lhs] == 0.0:  # used by no derivation of probability > 0 now: keep as it was
            productions += prods
            continue
        weights = [p.prob / total * math.prod(q.get(s, 1.0) for s in p.rhs) / q[lhs] for p in prods]
        norm = math.fsum(weights)  # 1 up to rounding: q is a fixed point
        productions += [
            Production(p.lhs, p.rhs, w / norm) for p, w in zip(prods, weights, strict=True)
        ]
    return Grammar(tuple(productions), grammar.start)


def _has_cycle(successors: list[list[int]]) -> bool:
    """Whether the graph on ``0..n-1`` has a cycle (self-loops included): Kahn's algorithm
    fails to remove every node."""
    indegree = [0] * len(successors)
    for edges in successors:
        for child in edges:
            indegree[child] += 1
    ready = [z for z, d in enumerate(indegree) if d == 0]
    removed = 0
    while ready:
        removed += 1
        for child in successors[ready.pop()]:
            indegree[child] -= 1
            if indegree[child] == 0:
                ready.append(child)
    return removed < len(successors)


def _newton(
    component: list[int],
    expansions: list[list[tuple[float, tuple[int, ...]]]],
    q: list[float],
) -> list[float]:
    """The least fixed point on one recursive component, the values below it known (``q``)."""
    k = len(component)
    position = {z: j for j, z in enumerate(component)}
    # Per production: its row, a constant (probability times the children outside), and the
    # positions of the children inside (with repetition).
    rows, constants, insides = [], [], []
    for j, z in enumerate(component):
        for prob, children in expansions[z]:
            rows.append(j)
            outside = [q[c] for c in children if c not in position]
            constants.append(prob * math.prod(outside))
            insides.append([position[c] for c in children if c in position])
    x = np.zeros(k)
    for _ in range(MAX_NEWTON_STEPS):
        f = np.zeros(k)
        jac_rows, jac_cols, jac_vals = [], [], []
        for row, constant, inside in zip(rows, constants, insides, strict=True):
            values = [x[m] for m in inside]
            f[row] += constant * math.prod(values)
            for t, m in enumerate(inside):
                jac_rows.append(row)
                jac_cols.append(m)
                jac_vals.append(constant * math.prod(values[:t] + values[t + 1 :]))
        residual = f - x
        if not np.any(residual > 0.0):
            break
        jacobian = scipy.sparse.csr_matrix((jac_vals, (jac_rows, jac_cols)), shape=(k, k))
        system = scipy.sparse.identity(k, format="csr") - jacobian
        try:
            if k <= DENSE_LIMIT:
                step = np.linalg.solve(system.toarray(), residual)
            else:
                step = scipy.sparse.linalg.spsolve(system.tocsc(), residual)
        except np.linalg.LinAlgError:
            step = residual  # a Kleene step; Newton's matrix is regular on cleaned systems
        if not np.all(np.isfinite(step)):
            step = residual
        new = np.clip(x + step, x, 1.0)  # monotone from below, and a probability
        converged = float(np.max(new - x)) < 1e-15
        x = new
        if converged:
            break
    return [1.0 if value > 1.0 - TOLERANCE else float(value) for value in x]
