"""Graph questions about rules, shared by :func:`grammar.model.validate`, the structures of the
induction (:mod:`grammar.structure`), the naming and the parser's tables: which nonterminals are
reachable, which derive a terminal string, whether unit productions form a cycle, and the
strongly connected components of an integer-coded graph (left corners, recursion).

``rules`` maps every nonterminal to the right-hand sides of its productions (tuples of
symbols); a symbol is a nonterminal iff it is a key.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping, Sequence


def reachable(start: str, rules: Mapping[str, Iterable[tuple[str, ...]]]) -> list[str]:
    """The nonterminals reachable from ``start`` (itself first), in breadth-first order of
    discovery: productions in order, symbols left to right."""
    seen = {start}
    order = [start]
    queue = deque([start])
    while queue:
        for rhs in rules[queue.popleft()]:
            for symbol in rhs:
                if symbol in rules and symbol not in seen:
                    seen.add(symbol)
                    order.append(symbol)
                    queue.append(symbol)
    return order


def productive(rules: Mapping[str, Iterable[tuple[str, ...]]]) -> set[str]:
    """The nonterminals that derive at least one terminal string.

    Linear in the size of the rules: each production counts its nonterminal occurrences not yet
    known to be productive, and a nonterminal found productive decrements the productions that
    use it (a plain fixpoint over all rules is quadratic on long chains).
    """
    lhs_of: list[str] = []
    pending: list[int] = []
    users: dict[str, list[int]] = {}
    found: set[str] = set()
    queue: list[str] = []
    for lhs, rhss in rules.items():
        for rhs in rhss:
            index = len(lhs_of)
            lhs_of.append(lhs)
            nonterminals = [s for s in rhs if s in rules]
            pending.append(len(nonterminals))
            for symbol in nonterminals:
                users.setdefault(symbol, []).append(index)
            if not nonterminals and lhs not in found:
                found.add(lhs)
                queue.append(lhs)
    while queue:
        for index in users.get(queue.pop(), ()):
            pending[index] -= 1
            if pending[index] == 0 and lhs_of[index] not in found:
                found.add(lhs_of[index])
                queue.append(lhs_of[index])
    return found


def unit_cycle(rules: Mapping[str, Iterable[tuple[str, ...]]]) -> list[str]:
    """A cycle of unit productions (``A -> B``, ..., ``-> A``) as a list of nonterminals with
    the first repeated last, or ``[]``. Iterative depth-first search (no recursion limit)."""
    edges = {
        lhs: [rhs[0] for rhs in rhss if len(rhs) == 1 and rhs[0] in rules]
        for lhs, rhss in rules.items()
    }
    state: dict[str, int] = {}  # 1 on the path, 2 finished
    for root in rules:
        if root in state:
            continue
        stack: list[tuple[str, int]] = [(root, 0)]
        path: list[str] = []
        while stack:
            node, index = stack.pop()
            if index == 0:
                state[node] = 1
                path.append(node)
            if index < len(edges[node]):
                stack.append((node, index + 1))
                successor = edges[node][index]
                if state.get(successor) == 1:
                    return path[path.index(successor) :] + [successor]
                if successor not in state:
                    stack.append((successor, 0))
            else:
                state[node] = 2
                path.pop()
    return []


def strongly_connected_components(successors: Sequence[Sequence[int]]) -> list[list[int]]:
    """The strongly connected components of a graph on the nodes ``0..n-1``.

    Tarjan's algorithm, iterative (no recursion limit), linear in nodes plus edges.

    Args:
        successors: ``successors[v]`` lists the nodes that ``v`` has an edge to.

    Returns:
        The components, each listed after every component it has an edge to (children first:
        the reverse of a topological order of the condensation).
    """
    n = len(successors)
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    stack: list[int] = []
    components: list[list[int]] = []
    counter = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        work = [(root, iter(successors[root]))]
        while work:
            node, edges = work[-1]
            for child in edges:
                if index[child] < 0:  # descend; this node's remaining edges wait in ``edges``
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack[child] = True
                    work.append((child, iter(successors[child])))
                    break
                if on_stack[child] and index[child] < low[node]:
                    low[node] = index[child]
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    if low[node] < low[parent]:
                        low[parent] = low[node]
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack[member] = False
                        component.append(member)
                        if member == node:
                            break
                    components.append(component)
    return components
