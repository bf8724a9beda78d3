"""Vectorised (numpy) forest recursions, level by level, for large forests.

A node's level is ``span * (max unit depth + 2) + sublevel`` (see
:func:`grammar.packing.pack_forest`): every node's children lie on lower levels,
so one level is evaluated with a handful of array operations (gather, segment max / sum with
``reduceat``). Small forests are faster with the plain loops of :mod:`grammar.forest`; both give
the same numbers (tests compare them).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

_NEG_INF = -math.inf
_INT64_SAFE = float(2**62)


class LevelPlan:
    """Alternatives regrouped by the level of their node.

    Args:
        alt_start: (size + 1,) CSR offsets of the nodes' alternatives.
        left, right, production: (n_alternatives,) as in :class:`grammar.forest.ParseForest`.
        level: (size,) the level of each node.
    """

    def __init__(
        self,
        alt_start: list[int],
        left: list[int],
        right: list[int],
        production: list[int],
        level: list[int],
        n_productions: int,
    ) -> None:
        size = len(level)
        self.size = size
        self.n_productions = n_productions
        levels = np.asarray(level, dtype=np.int64)
        counts: NDArray[np.int64] = np.diff(np.asarray(alt_start, dtype=np.int64)).astype(np.int64)
        parent = np.repeat(np.arange(size), counts)
        node_order = np.argsort(levels, kind="stable")
        alt_order = np.argsort(levels[parent], kind="stable")
        self.alt_order = alt_order
        self.parent = parent[alt_order]
        self.left = np.asarray(left, dtype=np.int64)[alt_order]
        self.right = np.asarray(right, dtype=np.int64)[alt_order]
        prods = np.asarray(production, dtype=np.int64)[alt_order]
        self.production = np.where(prods < 0, n_productions, prods)  # sentinel: log 1
        _, node_counts = np.unique(levels[node_order], return_counts=True)
        node_bounds = np.concatenate([[0], np.cumsum(node_counts)])
        alt_bounds = np.concatenate([[0], np.cumsum(counts[node_order])])
        self.levels: list[tuple[NDArray[np.int64], int, int, NDArray[np.int64] | None]] = []
        for low, high in zip(node_bounds[:-1], node_bounds[1:], strict=True):
            nodes = node_order[low:high]
            reps = counts[nodes]
            a0, a1 = int(alt_bounds[low]), int(alt_bounds[high])
            if a1 - a0 == high - low:  # every node of the level has one alternative
                self.levels.append((nodes, a0, a1, None))
            else:
                segments = np.concatenate([[0], np.cumsum(reps)[:-1]])
                self.levels.append((nodes, a0, a1, segments))
        self.reps: NDArray[np.int64] = counts

    def _extended(self, log_probs: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.append(np.asarray(log_probs, dtype=np.float64), 0.0)

    def inside(
        self, log_probs: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(size + 1,) inside log-probabilities (last: the sentinel 0) and (n_alt,) values."""
        lp = self._extended(log_probs)
        inside = np.zeros(self.size + 1)
        values = np.empty(len(self.left))
        left, right, prod, reps = self.left, self.right, self.production, self.reps
        with np.errstate(divide="ignore", invalid="ignore"):
            for nodes, a0, a1, segments in self.levels:
                vals = inside[left[a0:a1]] + inside[right[a0:a1]] + lp[prod[a0:a1]]
                values[a0:a1] = vals
                if segments is None:
                    inside[nodes] = vals
                    continue
                top = np.maximum.reduceat(vals, segments)
                safe = np.where(top > _NEG_INF, top, 0.0)
                total = np.add.reduceat(np.exp(vals - np.repeat(safe, reps[nodes])), segments)
                inside[nodes] = safe + np.log(total)
        return inside, values

    def counts(
        self, log_probs: NDArray[np.float64], root: int
    ) -> tuple[float, NDArray[np.float64]]:
        """Inside log-probability of ``root`` and expected production counts (outside flow)."""
        inside, values = self.inside(log_probs)
        counts = np.zeros(self.n_productions)
        log_z = float(inside[root])
        if log_z == _NEG_INF:
            return log_z, counts
        flow = np.zeros(self.size + 1)
        flow[root] = 1.0
        shares = np.zeros(len(self.left))
        left, right, parent = self.left, self.right, self.parent
        with np.errstate(invalid="ignore"):
            for _, a0, a1, _ in reversed(self.levels):
                owners = parent[a0:a1]
                share = flow[owners] * np.exp(values[a0:a1] - inside[owners])
                share[np.isnan(share)] = 0.0
                shares[a0:a1] = share
                np.add.at(flow, left[a0:a1], share)
                np.add.at(flow, right[a0:a1], share)
        total = np.bincount(self.production, weights=shares, minlength=self.n_productions + 1)
        counts[:] = total[: self.n_productions]
        return log_z, counts

    def viterbi(self, log_probs: NDArray[np.float64]) -> tuple[NDArray[np.float64], list[int]]:
        """(size + 1,) best log-probabilities and the chosen alternative (original index)."""
        lp = self._extended(log_probs)
        best = np.zeros(self.size + 1)
        choice = np.zeros(self.size, dtype=np.int64)
        left, right, prod, reps = self.left, self.right, self.production, self.reps
        positions = np.arange(len(left))
        for nodes, a0, a1, segments in self.levels:
            vals = best[left[a0:a1]] + best[right[a0:a1]] + lp[prod[a0:a1]]
            if segments is None:
                best[nodes] = vals
                choice[nodes] = self.alt_order[a0:a1]
                continue
            top = np.maximum.reduceat(vals, segments)
            is_top = vals == np.repeat(top, reps[nodes])
            first = np.minimum.reduceat(np.where(is_top, positions[a0:a1], len(left)), segments)
            best[nodes] = top
            choice[nodes] = self.alt_order[first]
        return best, choice.tolist()

    def parse_count(self, root: int, allowed: list[bool] | None = None) -> int:
        """Exact number of trees of ``root``: int64 when it cannot overflow, else Python ints.

        Args:
            root: the node.
            allowed: per production, whether trees may use it (None: every production).
        """
        keep = None
        if allowed is not None:
            keep = np.append(np.asarray(allowed, dtype=bool), True)[self.production]
        with np.errstate(over="ignore", invalid="ignore"):
            estimate = self._count(np.float64, np.ones(1), keep)
        if float(np.max(estimate)) < _INT64_SAFE:
            return int(self._count(np.int64, np.ones(1, dtype=np.int64), keep)[root])
        return int(self._count(object, np.array([1], dtype=object), keep)[root])

    def _count(
        self, dtype: type, one: NDArray[np.generic], keep: NDArray[np.bool_] | None
    ) -> NDArray[np.generic]:
        count: NDArray[Any] = np.zeros(self.size + 1, dtype=dtype)
        count[self.size] = one[0]
        left, right = self.left, self.right
        for nodes, a0, a1, segments in self.levels:
            vals = count[left[a0:a1]] * count[right[a0:a1]]
            if keep is not None:
                vals = np.where(keep[a0:a1], vals, 0)
            count[nodes] = vals if segments is None else np.add.reduceat(vals, segments)
        return count
