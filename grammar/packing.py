"""The recogniser's chart, and packing it into a :class:`grammar.forest.ParseForest` (bottom-up)."""

from __future__ import annotations

from dataclasses import dataclass

from grammar.forest import ParseForest
from grammar.tables import ParserTables


@dataclass(frozen=True, slots=True)
class Chart:
    """What :meth:`grammar.earley.EarleyParser.parse` recognised, per column ``0..n``.

    Keys are the packed keys of :class:`grammar.tables.ParserTables`.

    Args:
        items: ``items[i]`` maps each item key (dot >= 1) ending in column ``i`` to the split
            points of its last symbol: where that symbol's recognition began.
        constituents: ``constituents[i]`` maps each constituent key ending in column ``i`` to
            the complete dotted rules recognised for it.
    """

    items: list[dict[int, list[int]]]
    constituents: list[dict[int, list[int]]]


def pack_forest(
    tables: ParserTables, sequence: tuple[str, ...], codes: list[int], chart: Chart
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
    n_nt = tables.n_nonterminals
    rule_dot = tables.rule_dot
    rule_production = tables.rule_production
    rule_next = tables.rule_next
    item_key = tables.item_key
    split_item = tables.split_item
    split_constituent = tables.split_constituent
    constituent_order = tables.constituent_order
    depth = tables.unit_depth
    item_level = tables.max_unit_depth + 1
    stride = tables.max_unit_depth + 2
    item_ids: dict[int, dict[int, int]] = {}  # item key -> column it ends in -> node
    alt_start = [0]
    left: list[int] = []
    right: list[int] = []
    prod: list[int] = []
    level: list[int] = []
    root = -1
    for i in range(1, n + 1):
        col_items = chart.items[i]
        col_cons = chart.constituents[i]
        cons_ids: dict[int, dict[int, int]] = {}  # nonterminal -> start -> node (ending at i)
        order = sorted(col_cons, key=constituent_order) if len(col_cons) > 1 else col_cons
        for ck in order:
            start, lhs = split_constituent(ck)
            node = len(level)
            by_start = cons_ids.get(lhs)
            if by_start is None:
                cons_ids[lhs] = {start: node}
            else:
                by_start[start] = node
            level.append((i - start) * stride + depth[lhs])
            for rule in col_cons[ck]:
                p = rule_production[rule]
                last = rule - 1  # the dot before the last symbol
                symbol = rule_next[last]
                if rule_dot[last] > 0:
                    before = item_key(start, last)
                    splits = col_items[before + 1]  # the dot moved over the last symbol
                    ids = item_ids[before]
                    left.extend([ids[k] for k in splits])
                    if symbol < n_nt:
                        ids = cons_ids[symbol]
                        right.extend([ids[k] for k in splits])
                    else:
                        right.extend([-1] * len(splits))
                    prod.extend([p] * len(splits))
                else:  # a one-symbol production: one alternative
                    left.append(-1)
                    right.append(cons_ids[symbol][start] if symbol < n_nt else -1)
                    prod.append(p)
            alt_start.append(len(left))
        if i == n:
            root = cons_ids.get(0, {}).get(0, -1)
            break
        for key, splits in col_items.items():
            start, rule = split_item(key)
            if rule_next[rule] < 0:
                continue  # complete: an alternative of its constituent
            node = len(level)
            columns = item_ids.get(key)
            if columns is None:
                item_ids[key] = {i: node}
            else:
                columns[i] = node
            level.append((i - start) * stride + item_level)
            last = rule - 1
            symbol = rule_next[last]
            if rule_dot[last] > 0:
                ids = item_ids[item_key(start, last)]
                left.extend([ids[k] for k in splits])
                if symbol < n_nt:
                    ids = cons_ids[symbol]
                    right.extend([ids[k] for k in splits])
                else:
                    right.extend([-1] * len(splits))
                prod.extend([-1] * len(splits))
            else:
                left.append(-1)
                right.append(cons_ids[symbol][start] if symbol < n_nt else -1)
                prod.append(-1)
            alt_start.append(len(left))
    if root < 0:  # pragma: no cover - _recognize returns None then
        return ParseForest.empty(tables.grammar, sequence)
    n_alt = alt_start[root + 1]
    return ParseForest(
        tables.grammar,
        sequence,
        alt_start[: root + 2],
        left[:n_alt],
        right[:n_alt],
        prod[:n_alt],
        level[: root + 1],
    )
