"""The packed parse forest of one sequence, and the computations on it.

The forest is a DAG whose nodes are in topological order (children first; the root, the start
symbol over the whole sequence, is last). Each node has alternatives ``(left, right,
production)``: its value is the sum over alternatives of ``value(left) * value(right) *
prob(production)``, with ``-1`` standing for "nothing" (value 1). Constituent nodes carry the
production in their alternatives; the Earley items in between carry ``-1``. Inside (Baker 1979),
parse counts and Viterbi are the same recursion in different semirings; expected rule counts
come from a top-down flow of posterior probability (the outside pass). The forest holds only
structure (integer production indices), so it is reused for any probabilities of the same
productions: the EM rounds of :mod:`grammar.inside_outside` never re-parse.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from grammar.errors import GrammarError
from grammar.forest_levels import LevelPlan
from grammar.model import Grammar
from grammar.tree import Tree

_NEG_INF = -math.inf


class ParseForest:
    """All parse trees of ``sequence`` under the structure of ``grammar``, packed.

    Built by :meth:`grammar.earley.EarleyParser.parse`; not meant to be constructed by hand.

    Args:
        grammar: the grammar parsed with; its productions define the indices of ``log_probs``.
        sequence: the parsed terminals.
        alt_start: (size + 1,) node ``v``'s alternatives are ``alt_start[v]:alt_start[v + 1]``.
        left: (n_alternatives,) node before the last symbol, or -1.
        right: (n_alternatives,) node of the last symbol, or -1 for a terminal.
        production: (n_alternatives,) production index for constituent alternatives, else -1.
        level: (size,) a level per node, every node above its children (for the vectorised
            recursions of :mod:`grammar.forest_levels`).
    """

    __slots__ = (
        "grammar",
        "sequence",
        "_alt_start",
        "_left",
        "_right",
        "_prod",
        "_level",
        "__dict__",
    )

    #: Forests with more alternatives than this use the vectorised recursions.
    VECTORISE_ABOVE = 3000

    def __init__(
        self,
        grammar: Grammar,
        sequence: tuple[str, ...],
        alt_start: list[int],
        left: list[int],
        right: list[int],
        production: list[int],
        level: list[int] | None = None,
    ) -> None:
        self.grammar = grammar
        self.sequence = sequence
        self._alt_start = alt_start
        self._left = left
        self._right = right
        self._prod = production
        self._level = level

    @classmethod
    def empty(cls, grammar: Grammar, sequence: tuple[str, ...]) -> ParseForest:
        """The forest of a sequence outside the language: no trees."""
        return cls(grammar, sequence, [0], [], [], [])

    # -- structure ---------------------------------------------------------------------------

    @property
    def size(self) -> int:
        """Number of packed nodes."""
        return len(self._alt_start) - 1

    @property
    def n_alternatives(self) -> int:
        """Number of packed alternatives (hyperedges)."""
        return len(self._left)

    @cached_property
    def _plan(self) -> LevelPlan | None:
        if self._level is None or self.n_alternatives <= self.VECTORISE_ABOVE:
            return None
        return LevelPlan(
            self._alt_start,
            self._left,
            self._right,
            self._prod,
            self._level,
            len(self.grammar.productions),
        )

    @cached_property
    def parse_count(self) -> int:
        """The exact number of parse trees (probability-0 productions included)."""
        return self._count_trees(None)

    def _count_trees(self, allowed: list[bool] | None) -> int:
        """Trees whose productions are all ``allowed`` (indexed by production; None: all)."""
        size = self.size
        if size == 0:
            return 0
        if self._plan is not None:
            return self._plan.parse_count(size - 1, allowed)
        starts, left, right = self._alt_start, self._left, self._right
        keep = None if allowed is None else [*allowed, True]  # index -1: no production
        prod = self._prod
        count = [0] * (size + 1)
        count[size] = 1  # index -1: "nothing"
        for v in range(size):
            total = 0
            for a in range(starts[v], starts[v + 1]):
                if keep is None or keep[prod[a]]:
                    total += count[left[a]] * count[right[a]]
            count[v] = total
        return count[size - 1]

    # -- probabilities -----------------------------------------------------------------------

    @cached_property
    def grammar_log_probs(self) -> NDArray[np.float64]:
        """(n_productions,) natural-log probabilities of the parsed grammar's productions."""
        return np.array([p.log_prob for p in self.grammar.productions], dtype=np.float64)

    @cached_property
    def log_inside(self) -> float:
        """log of the sum over parse trees of the product of their rule probabilities."""
        return self.log_inside_with(self.grammar_log_probs)

    @property
    def log_average(self) -> float:
        """The paper's likelihood (Sec. IV-A.1, eq. 4): log of the inside probability over the
        number of parse trees, counting the trees of probability > 0 only; -inf when there is
        none. See :meth:`log_average_with`."""
        return self.log_average_with(self.grammar_log_probs)

    @cached_property
    def positive_parse_count(self) -> int:
        """The number of parse trees of probability > 0 under the parsed grammar."""
        return self.positive_parse_count_with(self.grammar_log_probs)

    def positive_parse_count_with(self, log_probs: NDArray[np.float64]) -> int:
        """The number of parse trees that use no production of probability 0.

        Args:
            log_probs: (n_productions,) natural logs aligned with ``grammar.productions``.
        """
        allowed = np.asarray(self._check(log_probs)[:-1]) > _NEG_INF
        if bool(np.all(allowed)):
            return self.parse_count
        return self._count_trees(allowed.tolist())

    def log_average_with(self, log_probs: NDArray[np.float64]) -> float:
        """Eq. (4)'s average under other probabilities of the same productions.

        ``|parse(d, G)|`` counts the trees of probability > 0: a tree through a probability-0
        production is not a derivation of the PCFG, so a production that EM or the user set to
        0 does not dilute the average (and the average does not change when such a production
        is added or removed). The exact tree count is :attr:`parse_count`.

        Args:
            log_probs: (n_productions,) natural logs aligned with ``grammar.productions``.
        """
        count = self.positive_parse_count_with(log_probs)
        if count == 0:
            return _NEG_INF
        return self.log_inside_with(log_probs) - math.log(count)

    def _check(self, log_probs: NDArray[np.float64]) -> list[float]:
        values = np.asarray(log_probs, dtype=np.float64)
        if values.shape != (len(self.grammar.productions),):
            raise GrammarError(
                f"log_probs has shape {values.shape}, expected "
                f"({len(self.grammar.productions)},): one entry per production"
            )
        return [*values.tolist(), 0.0]  # index -1: no production

    def _inside(self, lp: list[float]) -> list[float]:
        size = self.size
        starts, left, right, prod = self._alt_start, self._left, self._right, self._prod
        inside = [0.0] * (size + 1)
        exp, log = math.exp, math.log
        for v in range(size):
            a0 = starts[v]
            a1 = starts[v + 1]
            if a1 - a0 == 1:
                inside[v] = inside[left[a0]] + inside[right[a0]] + lp[prod[a0]]
                continue
            values = [inside[left[a]] + inside[right[a]] + lp[prod[a]] for a in range(a0, a1)]
            top = max(values)
            if top == _NEG_INF:
                inside[v] = top
            else:
                inside[v] = top + log(sum([exp(x - top) for x in values]))
        return inside

    @cached_property
    def _single_tree(self) -> tuple[list[int], list[int]] | None:
        """``(productions, uses)`` when the sequence has exactly one tree, else None.

        A walk from the root that meets a node with two alternatives stops: every alternative
        of a node reachable from the root completes to a tree, so that means >= 2 trees.
        """
        if self.size == 0:
            return None
        starts, left, right, prod = self._alt_start, self._left, self._right, self._prod
        uses: dict[int, int] = {}
        stack = [self.size - 1]
        while stack:
            v = stack.pop()
            a = starts[v]
            if starts[v + 1] - a != 1:
                return None
            p = prod[a]
            if p >= 0:
                uses[p] = uses.get(p, 0) + 1
            if left[a] >= 0:
                stack.append(left[a])
            if right[a] >= 0:
                stack.append(right[a])
        return list(uses), list(uses.values())

    def log_inside_with(self, log_probs: NDArray[np.float64]) -> float:
        """The inside log-probability under other probabilities of the same productions.

        Args:
            log_probs: (n_productions,) natural logs, aligned with ``grammar.productions``.
        """
        if self.size == 0:
            return _NEG_INF
        lp = self._check(log_probs)
        single = self._single_tree
        if single is not None:
            return sum([lp[p] * n for p, n in zip(*single, strict=True)])
        if self._plan is not None:
            return float(self._plan.inside(np.asarray(lp[:-1]))[0][self.size - 1])
        return self._inside(lp)[self.size - 1]

    def expected_counts(
        self, log_probs: NDArray[np.float64] | None = None
    ) -> tuple[float, NDArray[np.float64]]:
        """Posterior expected number of uses of each production in a parse of the sequence.

        Args:
            log_probs: (n_productions,) natural logs aligned with ``grammar.productions``;
                default: the parsed grammar's.

        Returns:
            ``(log_inside, counts)`` with ``counts`` of shape (n_productions,); all zeros when
            the sequence has probability 0.
        """
        n_prod = len(self.grammar.productions)
        counts = np.zeros(n_prod, dtype=np.float64)
        size = self.size
        if size == 0:
            return _NEG_INF, counts
        lp = self._check(self.grammar_log_probs if log_probs is None else log_probs)
        single = self._single_tree
        if single is not None:  # one tree: its log-probability, and its uses as the counts
            productions, uses = single
            log_z = sum([lp[p] * n for p, n in zip(productions, uses, strict=True)])
            if log_z > _NEG_INF:
                counts[productions] = uses
            return log_z, counts
        if self._plan is not None:
            return self._plan.counts(np.asarray(lp[:-1]), size - 1)
        inside = self._inside(lp)
        log_z = inside[size - 1]
        if log_z == _NEG_INF:
            return log_z, counts
        starts, left, right, prod = self._alt_start, self._left, self._right, self._prod
        # flow[v]: posterior probability that node v is in the tree (top-down, in [0, 1]).
        flow = [0.0] * (size + 1)
        flow[size - 1] = 1.0
        total = [0.0] * (n_prod + 1)
        exp = math.exp
        for v in range(size - 1, -1, -1):
            mass = flow[v]
            if mass == 0.0:
                continue
            a0 = starts[v]
            a1 = starts[v + 1]
            if a1 - a0 == 1:
                flow[left[a0]] += mass
                flow[right[a0]] += mass
                total[prod[a0]] += mass
                continue
            node_inside = inside[v]
            for a in range(a0, a1):
                la, ra, pa = left[a], right[a], prod[a]
                share = mass * exp(inside[la] + inside[ra] + lp[pa] - node_inside)
                flow[la] += share
                flow[ra] += share
                total[pa] += share
        counts[:] = total[:n_prod]
        return log_z, counts

    # -- Viterbi -----------------------------------------------------------------------------

    def viterbi(self) -> tuple[float, Tree] | None:
        """The most probable parse tree and its log-probability; None when there is none."""
        return self.viterbi_with(self.grammar_log_probs)

    def viterbi_with(self, log_probs: NDArray[np.float64]) -> tuple[float, Tree] | None:
        """As :meth:`viterbi` under other probabilities of the same productions.

        Ties go to the alternative found first (deterministic for a given grammar).
        """
        size = self.size
        if size == 0:
            return None
        lp = self._check(log_probs)
        if self._plan is not None:
            values, chosen = self._plan.viterbi(np.asarray(lp[:-1]))
            return float(values[size - 1]), self._tree(chosen)
        starts, left, right, prod = self._alt_start, self._left, self._right, self._prod
        best = [0.0] * (size + 1)
        choice = [0] * size
        for v in range(size):
            a0 = starts[v]
            top = best[left[a0]] + best[right[a0]] + lp[prod[a0]]
            arg = a0
            for a in range(a0 + 1, starts[v + 1]):
                value = best[left[a]] + best[right[a]] + lp[prod[a]]
                if value > top:
                    top, arg = value, a
            best[v] = top
            choice[v] = arg
        return best[size - 1], self._tree(choice)

    def _tree(self, choice: list[int]) -> Tree:
        """Assemble the tree of the chosen alternatives, children before parents (no recursion)."""
        productions = self.grammar.productions
        left, right, prod = self._left, self._right, self._prod
        # Expand each used constituent into (production, [child node or -1 per rhs symbol]).
        expansion: dict[int, tuple[int, list[int]]] = {}
        stack = [self.size - 1]
        while stack:
            node = stack.pop()
            a = choice[node]
            p = prod[a]
            children = []
            while True:
                children.append(right[a])
                if right[a] >= 0:
                    stack.append(right[a])
                if left[a] < 0:
                    break
                a = choice[left[a]]
            children.reverse()
            expansion[node] = (p, children)
        trees: dict[int, Tree] = {}
        for node in sorted(expansion):
            p, children = expansion[node]
            rhs = productions[p].rhs
            trees[node] = Tree(
                productions[p].lhs,
                tuple(rhs[i] if c < 0 else trees[c] for i, c in enumerate(children)),
            )
        return trees[self.size - 1]

    def __repr__(self) -> str:
        return (
            f"ParseForest({len(self.sequence)} symbols, {self.size} nodes, "
            f"{self.n_alternatives} alternatives)"
        )
