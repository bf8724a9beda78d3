"""Packing an Earley chart into a :class:`grammar.forest.ParseForest` (bottom-up)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from grammar.forest import ParseForest

if TYPE_CHECKING:
    from grammar.earley import EarleyParser


def pack_forest(
    parser: EarleyParser,
    sequence: tuple[str, ...],
    codes: list[int],
    items: list[dict[int, list[int]]],
    constituents: list[dict[int, list[int]]],
) -> ParseForest:
    """Pack the chart's trees into a DAG, numbering nodes bottom-up (children first).

    Nodes are constituents ``(lhs, start, end)`` (their alternatives carry the production,
    so complete items need no node of their own) and incomplete items ``(dotted rule,
    start, end)`` with dot >= 1. Every alternative is ``(left, right, production)``: the
    item before the last symbol (-1 when dot is 1), the constituent of the last symbol (-1
    for a terminal) and the production (-1 for items). Column by column, constituents by
    decreasing start and, within one start, by unit depth, then the column's items: an
    order in which every node follows its children. Nodes numbered after the root are
    dropped (they cannot be below it).
    """
    n = len(codes)
    n_nt = parser.n_nonterminals
    n_dr = parser.n_dotted
    dr_dot = parser.dr_dot
    dr_prod = parser.dr_prod
    dr_next = parser.dr_next
    depth = parser.unit_depth
    item_level = parser.max_unit_depth + 1
    stride = parser.max_unit_depth + 2
    item_ids: list[dict[int, int]] = [{} for _ in range(n + 1)]
    alt_start = [0]
    left: list[int] = []
    right: list[int] = []
    prod: list[int] = []
    level: list[int] = []
    root = -1
    for i in range(1, n + 1):
        col_items = items[i]
        col_cons = constituents[i]
        cons_ids: dict[int, int] = {}
        order = sorted(col_cons, key=lambda ck: (-(ck // n_nt), depth[ck % n_nt]))
        for ck in order:
            start, lhs = divmod(ck, n_nt)
            node = len(level)
            cons_ids[ck] = node
            level.append((i - start) * stride + depth[lhs])
            base = start * n_dr
            for dr in col_cons[ck]:
                p = dr_prod[dr]
                last = dr - 1
                symbol = dr_next[last]
                if dr_dot[last] > 0:
                    key = base + last
                    splits = col_items[base + dr]
                    left.extend([item_ids[k][key] for k in splits])
                    if symbol < n_nt:
                        right.extend([cons_ids[k * n_nt + symbol] for k in splits])
                    else:
                        right.extend([-1] * len(splits))
                    prod.extend([p] * len(splits))
                else:  # a one-symbol production: one alternative
                    left.append(-1)
                    right.append(cons_ids[ck - lhs + symbol] if symbol < n_nt else -1)
                    prod.append(p)
            alt_start.append(len(left))
        if i == n:
            root = cons_ids.get(0, -1)
            break
        ids = item_ids[i]
        for key, splits in col_items.items():
            dr = key % n_dr
            if dr_next[dr] < 0:
                continue  # complete: an alternative of its constituent
            start = key // n_dr
            node = len(level)
            ids[key] = node
            level.append((i - start) * stride + item_level)
            last = dr - 1
            symbol = dr_next[last]
            if dr_dot[last] > 0:
                before = start * n_dr + last
                left.extend([item_ids[k][before] for k in splits])
                if symbol < n_nt:
                    right.extend([cons_ids[k * n_nt + symbol] for k in splits])
                else:
                    right.extend([-1] * len(splits))
                prod.extend([-1] * len(splits))
            else:
                left.append(-1)
                right.append(cons_ids[start * n_nt + symbol] if symbol < n_nt else -1)
                prod.append(-1)
            alt_start.append(len(left))
    if root < 0:  # pragma: no cover - _recognize returns None then
        return ParseForest.empty(parser.grammar, sequence)
    n_alt = alt_start[root + 1]
    return ParseForest(
        parser.grammar,
        sequence,
        alt_start[: root + 2],
        left[:n_alt],
        right[:n_alt],
        prod[:n_alt],
        level[: root + 1],
    )
