"""Parse trees: printing, leaves, and the drawing layout (grammar.tree.layout)."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from grammar.tree import PlacedNode, Tree, layout

terminals = st.sampled_from(["a", "b", "c"])
nonterminals = st.sampled_from(["S", "A", "B"])


def subtrees(inner: st.SearchStrategy[Tree | str]) -> st.SearchStrategy[Tree]:
    return st.builds(Tree, nonterminals, st.lists(inner, min_size=1, max_size=3).map(tuple))


trees = subtrees(st.recursive(terminals, subtrees, max_leaves=12))


def test_a_small_tree_exactly():
    tree = Tree("S", (Tree("A", ("a", "b")), "c"))
    assert layout(tree) == (
        PlacedNode("S", 1.25, 0, -1, False),  # over its first (0.5) and last (2.0) child
        PlacedNode("A", 0.5, 1, 0, False),
        PlacedNode("a", 0.0, 2, 1, True),
        PlacedNode("b", 1.0, 2, 1, True),
        PlacedNode("c", 2.0, 2, 0, True),  # terminals all on the bottom row
    )


@settings(max_examples=200, deadline=None)
@given(tree=trees)
def test_layout_invariants(tree):
    nodes = layout(tree)
    leaves = [node for node in nodes if node.is_terminal]
    assert tuple(node.label for node in leaves) == tree.leaves()
    assert [node.x for node in leaves] == [float(i) for i in range(len(leaves))]
    bottom = max(node.row for node in nodes)
    assert all(node.row == bottom for node in leaves)
    assert len(nodes) == len(tree.productions()) + len(leaves)
    assert nodes[0].parent == -1 and nodes[0].row == 0 and nodes[0].label == tree.label
    children: dict[int, list[PlacedNode]] = {}
    for index, node in enumerate(nodes[1:], start=1):
        assert 0 <= node.parent < index  # pre-order: parents first
        children.setdefault(node.parent, []).append(node)
        parent = nodes[node.parent]
        assert not parent.is_terminal
        assert node.row > parent.row
        if not node.is_terminal:
            assert node.row == parent.row + 1
    for index, below in children.items():
        assert nodes[index].x == (below[0].x + below[-1].x) / 2
        assert [c.x for c in below] == sorted(c.x for c in below)
    # Nodes of one row are at least one leaf spacing apart: their labels never overlap.
    for row in range(bottom + 1):
        xs = sorted(node.x for node in nodes if node.row == row)
        assert all(b - a >= 1.0 for a, b in zip(xs, xs[1:], strict=False))


def test_a_tree_600_levels_deep_lays_out_without_recursion():
    tree: Tree | str = "a"
    for _ in range(600):
        tree = Tree("S", ("a", tree))
    assert isinstance(tree, Tree)
    nodes = layout(tree)
    assert len(nodes) == 1201 and max(node.row for node in nodes) == 600
