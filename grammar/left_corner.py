"""The probabilistic left-corner closure ``R_L = (I - P_L)^-1`` of Stolcke (1995), applied sparsely.

``P_L[x, y]`` is the total probability of the productions of ``x`` that begin with the
nonterminal ``y``; ``R_L[x, y]`` sums it over left-corner chains of any length, left recursion
included. Prediction needs ``forward @ R_L`` for the few nonterminals an Earley column waits
for. A dense ``R_L`` costs N^2 memory and an N^3 inverse (measured in the README,
"Benchmarks"); here the row vector is propagated instead, ``x = forward + x P_L``, through the
strongly connected components of the left-corner graph in topological order (parents first),
touching only the components the forward mass reaches. Only a component with a cycle needs an
inverse, of its own block: dense for small components, a sparse LU factorisation for large ones.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from grammar.errors import GrammarError
from grammar.tables import ParserTables

_NEG_INF = -math.inf

#: Components with more nonterminals than this are solved with a sparse LU factorisation.
DENSE_LIMIT = 200

CYCLE_OF_PROBABILITY_ONE = (
    "the grammar's left-corner relation has a cycle of probability 1 (a nonterminal that never "
    "derives a terminal first): prefix probabilities are undefined"
)


class LeftCornerClosure:
    """``forward @ R_L`` for one grammar's probabilities.

    Args:
        tables: the grammar's structure.
        probs: (n_productions,) the probabilities to use, aligned with the productions.

    Raises:
        GrammarError: a component's block ``I - P_L`` is singular or its inverse is not
            non-negative: a left-corner cycle of probability 1.
    """

    def __init__(self, tables: ParserTables, probs: Sequence[float]) -> None:
        n_nt = tables.n_nonterminals
        weights: list[dict[int, float]] = [{} for _ in range(n_nt)]
        for p, lhs in enumerate(tables.production_lhs):
            head = tables.production_rhs[p][0]
            if head < n_nt and probs[p] > 0.0:
                row = weights[lhs]
                row[head] = row.get(head, 0.0) + probs[p]
        components = tables.left_corner_components
        count = len(components)
        # Parents first: Tarjan lists a component after those it reaches, so reverse the rank.
        self._rank = [0] * n_nt
        for position, component in enumerate(components):
            for z in component:
                self._rank[z] = count - 1 - position
        self._members: list[tuple[int, ...]] = [()] * count
        for position, component in enumerate(components):
            self._members[count - 1 - position] = component
        rank = self._rank
        self._exits = [
            [(y, w) for y, w in row.items() if rank[y] != rank[x]] for x, row in enumerate(weights)
        ]
        # Per component: None (no cycle: R is the identity on it), a scalar (a self-loop), a
        # dense block inverse, or a sparse LU factorisation of I - P_CC.
        self._solvers: list[Any] = [None] * count
        for r, members in enumerate(self._members):
            if len(members) == 1:
                (z,) = members
                loop = weights[z].get(z, 0.0)
                if loop > 0.0:
                    if loop >= 1.0:
                        raise GrammarError(CYCLE_OF_PROBABILITY_ONE)
                    self._solvers[r] = 1.0 / (1.0 - loop)
                continue
            self._solvers[r] = _block_solver(members, weights)

    def apply(self, forward: Mapping[int, float]) -> dict[int, float]:
        """``log(exp(forward) @ R_L)`` on the nonterminals it is positive for.

        Args:
            forward: nonterminal -> log forward mass (-inf entries are ignored).

        Returns:
            nonterminal -> log predicted mass, for every nonterminal reached.
        """
        finite = {x: a for x, a in forward.items() if a > _NEG_INF}
        if not finite:
            return {}
        top = max(finite.values())
        mass = {x: math.exp(a - top) for x, a in finite.items()}
        rank, members_of, exits, solvers = self._rank, self._members, self._exits, self._solvers
        pending = sorted({rank[x] for x in mass})
        queued = set(pending)
        predicted: dict[int, float] = {}
        while pending:
            r = heapq.heappop(pending)
            members = members_of[r]
            solver = solvers[r]
            if solver is None or isinstance(solver, float):
                (z,) = members
                values = [mass.get(z, 0.0) * (1.0 if solver is None else solver)]
            else:
                inflow = np.array([mass.get(z, 0.0) for z in members])
                values = solver(inflow).tolist()
            for z, value in zip(members, values, strict=True):
                if value <= 0.0:
                    continue
                predicted[z] = value
                for y, w in exits[z]:
                    mass[y] = mass.get(y, 0.0) + value * w
                    if rank[y] not in queued:
                        queued.add(rank[y])
                        heapq.heappush(pending, rank[y])
        return {z: math.log(value) + top for z, value in predicted.items()}


def _block_solver(members: tuple[int, ...], weights: list[dict[int, float]]) -> Any:
    """``b -> b (I - P_CC)^-1`` for one component (a row vector), checked non-negative."""
    k = len(members)
    position = {z: j for j, z in enumerate(members)}
    rows, cols, vals = [], [], []
    for j, z in enumerate(members):
        for y, w in weights[z].items():
            if y in position:
                rows.append(j)
                cols.append(position[y])
                vals.append(w)
    block = scipy.sparse.csc_matrix((vals, (rows, cols)), shape=(k, k))
    system = scipy.sparse.identity(k, format="csc") - block
    if k <= DENSE_LIMIT:
        try:
            inverse = np.linalg.inv(system.toarray())
        except np.linalg.LinAlgError:
            raise GrammarError(CYCLE_OF_PROBABILITY_ONE) from None
        if not np.all(np.isfinite(inverse)) or np.min(inverse) < -1e-9:
            raise GrammarError(CYCLE_OF_PROBABILITY_ONE)
        inverse = np.maximum(inverse, 0.0)
        return lambda inflow: inflow @ inverse
    try:
        factor = scipy.sparse.linalg.splu(system)
    except RuntimeError:  # exactly singular
        raise GrammarError(CYCLE_OF_PROBABILITY_ONE) from None
    # R >= 0 entrywise iff the spectral radius of P_CC is below 1; R @ 1 and 1 @ R show it.
    ones = np.ones(k)
    for trans in ("N", "T"):
        check = factor.solve(ones, trans=trans)
        if not np.all(np.isfinite(check)) or np.min(check) < -1e-9:
            raise GrammarError(CYCLE_OF_PROBABILITY_ONE)
    return lambda inflow: np.maximum(factor.solve(inflow, trans="T"), 0.0)
