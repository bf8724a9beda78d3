"""Parse trees: immutable, printable as brackets ``(START (MOVE pick_near (TO ...)))``, and
laid out for drawing (:func:`layout`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Tree:
    """A parse tree node: a nonterminal and its children (subtrees or terminal names).

    Args:
        label: the nonterminal at this node.
        children: the right-hand side of the production used here, expanded: a ``Tree`` for a
            nonterminal, the terminal's name for a terminal.
    """

    label: str
    children: tuple[Tree | str, ...]

    def __str__(self) -> str:
        # Iterative so that trees hundreds of levels deep (right recursion) print fine.
        parts: list[str] = []
        stack: list[Tree | str] = [self]
        while stack:
            item = stack.pop()
            if isinstance(item, Tree):
                parts.append(f"({item.label}")
                stack.append(")")
                for child in reversed(item.children):
                    stack.append(child)
                    stack.append(" ")
            else:
                parts.append(item)
        return "".join(parts)

    def leaves(self) -> tuple[str, ...]:
        """The terminals of the tree, left to right."""
        return tuple(label for label, _ in self._walk() if label is not None)

    def productions(self) -> list[tuple[str, tuple[str, ...]]]:
        """The productions used, ``(lhs, rhs)``, in pre-order (one entry per use)."""
        return [node for _, node in self._walk() if node is not None]

    def _walk(self) -> list[tuple[str | None, tuple[str, tuple[str, ...]] | None]]:
        out: list[tuple[str | None, tuple[str, tuple[str, ...]] | None]] = []
        stack: list[Tree | str] = [self]
        while stack:
            item = stack.pop()
            if isinstance(item, Tree):
                rhs = tuple(c.label if isinstance(c, Tree) else c for c in item.children)
                out.append((None, (item.label, rhs)))
                stack.extend(reversed(item.children))
            else:
                out.append((item, None))
        return out


@dataclass(frozen=True, slots=True)
class PlacedNode:
    """One node of a tree's drawing, from :func:`layout`.

    Args:
        label: the nonterminal, or the terminal's name.
        x: horizontal position, in leaf spacings (the sentence's terminals are at 0, 1, ...).
        row: vertical position, rows from the top (the root is row 0).
        parent: index of the parent in the layout, -1 for the root.
        is_terminal: whether the node is a terminal (a leaf).
    """

    label: str
    x: float
    row: int
    parent: int
    is_terminal: bool


def layout(tree: Tree) -> tuple[PlacedNode, ...]:
    """Where to draw each node of ``tree``: the terminals in sentence order on the bottom row,
    one leaf spacing apart; each nonterminal one row below its parent, centred over its first
    and last child.

    Nodes on one row cover disjoint runs of leaves, and a nonterminal lies over its own run, so
    two nodes of a row are at least one leaf spacing apart (labels narrower than that never
    overlap). Iterative: trees hundreds of levels deep are fine.

    Returns:
        The nodes in pre-order (a parent before its children, children left to right).
    """
    labels: list[str] = []
    parents: list[int] = []
    rows: list[int] = []
    terminal: list[bool] = []
    children: list[list[int]] = []
    stack: list[tuple[Tree | str, int, int]] = [(tree, -1, 0)]
    while stack:
        item, parent, row = stack.pop()
        index = len(labels)
        if parent >= 0:
            children[parent].append(index)
        parents.append(parent)
        rows.append(row)
        children.append([])
        if isinstance(item, Tree):
            labels.append(item.label)
            terminal.append(False)
            stack.extend((child, index, row + 1) for child in reversed(item.children))
        else:
            labels.append(item)
            terminal.append(True)
    bottom = 1 + max(row for row, leaf in zip(rows, terminal, strict=True) if not leaf)
    x = [0.0] * len(labels)
    leaves = 0
    for index, leaf in enumerate(terminal):  # pre-order meets the leaves left to right
        if leaf:
            x[index] = float(leaves)
            rows[index] = bottom
            leaves += 1
    for index in reversed(range(len(labels))):  # children before parents
        if not terminal[index]:
            below = children[index]
            x[index] = (x[below[0]] + x[below[-1]]) / 2.0
    return tuple(
        PlacedNode(labels[i], x[i], rows[i], parents[i], terminal[i]) for i in range(len(labels))
    )
