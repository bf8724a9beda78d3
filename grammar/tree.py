"""Parse trees: immutable, printable as brackets ``(START (MOVE pick_near (TO ...)))``."""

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
