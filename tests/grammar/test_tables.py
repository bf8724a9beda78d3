"""The parser's tables (grammar.tables), strongly connected components (grammar.rule_graph) and
the sparse left-corner closure (grammar.left_corner), each against a brute-force oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from grammar import left_corner
from grammar.earley import EarleyParser
from grammar.errors import GrammarError
from grammar.left_corner import LeftCornerClosure
from grammar.rule_graph import strongly_connected_components
from grammar.tables import ParserTables
from grammar.text import parse_grammar

SETTINGS = settings(
    max_examples=50,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


@st.composite
def digraphs(draw: st.DrawFn) -> list[list[int]]:
    n = draw(st.integers(1, 9))
    return [draw(st.lists(st.integers(0, n - 1), max_size=4)) for _ in range(n)]


def reach(successors: list[list[int]]) -> list[set[int]]:
    """Reflexive-transitive reachability by a search from every node."""
    out = []
    for root in range(len(successors)):
        seen, stack = {root}, [root]
        while stack:
            for child in successors[stack.pop()]:
                if child not in seen:
                    seen.add(child)
                    stack.append(child)
        out.append(seen)
    return out


@SETTINGS
@given(successors=digraphs())
def test_components_are_mutual_reachability_classes_children_first(successors):
    components = strongly_connected_components(successors)
    reachable = reach(successors)
    assert sorted(z for c in components for z in c) == list(range(len(successors)))
    index = {z: i for i, c in enumerate(components) for z in c}
    for u in range(len(successors)):
        for v in range(len(successors)):
            assert (index[u] == index[v]) == (v in reachable[u] and u in reachable[v])
            if v in reachable[u]:
                assert index[v] <= index[u]  # what u reaches is listed no later than u


def test_components_of_a_long_chain_need_no_recursion():
    n = 20_000
    chain = [[i + 1] for i in range(n - 1)] + [[0]]
    assert len(strongly_connected_components(chain)) == 1
    assert strongly_connected_components(chain[:-1] + [[]]) == [[i] for i in reversed(range(n))]


def left_recursive_grammars(random_grammars):  # type: ignore[no-untyped-def]
    """Up to three nonterminals, two terminals, short productions: left recursion, unit
    productions and probability-0 productions are common."""
    return random_grammars(("S", "A", "B"), ("a", "b"), 3, 5)


@SETTINGS
@given(data=st.data())
def test_first_sets_unit_order_and_keys(random_grammars, data):
    grammar = data.draw(left_recursive_grammars(random_grammars))
    tables = ParserTables.from_grammar(grammar)
    n_nt = tables.n_nonterminals
    # FIRST by the textbook fixpoint.
    first: list[set[int]] = [set() for _ in range(n_nt)]
    changed = True
    while changed:
        changed = False
        for p, lhs in enumerate(tables.production_lhs):
            head = tables.production_rhs[p][0]
            new = first[head] if head < n_nt else {head}
            if not new <= first[lhs]:
                first[lhs] |= new
                changed = True
    assert [set(f) for f in tables.first] == first
    units: list[list[int]] = [[] for _ in range(n_nt)]
    for p, lhs in enumerate(tables.production_lhs):
        rhs = tables.production_rhs[p]
        if len(rhs) == 1 and rhs[0] < n_nt:
            assert tables.unit_depth[lhs] > tables.unit_depth[rhs[0]]
            units[lhs].append(rhs[0])
    for z, below in enumerate(units):  # the definition: 1 + the deepest below, 0 for none
        expected = 1 + max(tables.unit_depth[y] for y in below) if below else 0
        assert tables.unit_depth[z] == expected
    assert tables.max_unit_depth == max(tables.unit_depth)
    for start in (0, 3):
        for rule in range(tables.n_dotted):
            key = tables.item_key(start, rule)
            assert tables.split_item(key) == (start, rule)
            assert tables.item_rule(key) == rule
            assert tables.item_rule(key + 1) == rule + 1 or rule + 1 == tables.n_dotted
            lhs = tables.rule_lhs[rule]
            assert tables.split_constituent(tables.completed(key)) == (start, lhs)


@SETTINGS
@given(data=st.data())
def test_prediction_walk_equals_the_left_corner_closure(random_grammars, data):
    """The recogniser's pruned walk predicts exactly the rules of the old definition: every
    production of every left-corner descendant whose first symbol can begin the token."""
    grammar = data.draw(left_recursive_grammars(random_grammars))
    parser = EarleyParser(grammar)
    tables = parser.tables
    n_nt = tables.n_nonterminals
    heads = [[tables.production_rhs[p][0] for p in prods] for prods in tables.productions_of]
    closure = reach([[h for h in hs if h < n_nt] for hs in heads])

    def can_begin(symbol: int, token: int) -> bool:
        return symbol == token or (symbol < n_nt and token in tables.first[symbol])

    for z in range(n_nt):
        for token in tables.terminal_code.values():
            expected = sorted(
                tables.production_first_rule[p]
                for y in closure[z]
                for p in tables.productions_of[y]
                if can_begin(tables.production_rhs[p][0], token)
            )
            assert list(parser._predicted(z, token)) == expected


def dense_closure(tables: ParserTables, probs: list[float]) -> np.ndarray:
    """The old way: (I - P_L)^-1 by a dense inverse."""
    n_nt = tables.n_nonterminals
    matrix = np.zeros((n_nt, n_nt))
    for p, lhs in enumerate(tables.production_lhs):
        head = tables.production_rhs[p][0]
        if head < n_nt:
            matrix[lhs, head] += probs[p]
    return np.linalg.inv(np.eye(n_nt) - matrix)


@pytest.mark.parametrize("dense_limit", [200, 0])
@SETTINGS
@given(data=st.data(), seed=st.integers(0, 2**16))
def test_sparse_left_corner_closure_equals_the_dense_inverse(
    random_grammars, data, seed, dense_limit
):
    grammar = data.draw(left_recursive_grammars(random_grammars))
    tables = ParserTables.from_grammar(grammar)
    probs = [p.prob for p in grammar.productions]
    try:
        inverse = dense_closure(tables, probs)
    except np.linalg.LinAlgError:
        assume(False)
        raise
    assume(np.all(np.isfinite(inverse)) and np.min(inverse) > -1e-9 and np.max(inverse) < 1e6)
    original = left_corner.DENSE_LIMIT
    left_corner.DENSE_LIMIT = dense_limit  # 0: every cyclic component takes the sparse LU path
    try:
        closure = LeftCornerClosure(tables, probs)
    finally:
        left_corner.DENSE_LIMIT = original
    rng = np.random.default_rng(seed)
    n_nt = tables.n_nonterminals
    support = rng.choice(n_nt, size=rng.integers(1, n_nt + 1), replace=False)
    forward = {int(x): float(rng.normal(0.0, 3.0)) for x in support}
    got = closure.apply(forward)
    row = np.zeros(n_nt)
    for x, value in forward.items():
        row[x] = math.exp(value)
    expected = row @ np.maximum(inverse, 0.0)
    for y in range(n_nt):
        if expected[y] > 1e-300:
            assert got[y] == pytest.approx(math.log(expected[y]), abs=1e-9)
        else:
            assert y not in got


def test_a_deep_unit_chain_and_a_long_left_corner_chain_parse():
    """3,000 unit productions deep and a 4,000-rule left-corner chain: the tables are built
    without recursion or quadratic closures (the latter took 15 s and 750 MB before)."""
    chain = [f"N{i} -> N{i + 1}" for i in range(3000)]
    grammar = parse_grammar("\n".join(["START -> N0", *chain, "N3000 -> a | N0 b"]))
    parser = EarleyParser(grammar)
    assert parser.tables.max_unit_depth == 3001  # START -> N0 -> ... -> N3000
    forest = parser.parse(["a", "b", "b"])
    assert forest.parse_count == 1
    assert forest.log_inside == pytest.approx(3 * math.log(0.5))  # N3000 -> N0 b, N0 b, a
    assert parser.next_distribution(["a"]) == pytest.approx({"a": 0.0, "b": 0.5, "<end>": 0.5})
    n = 4000
    rules = [f"N{i} -> N{i + 1} t{i % 50} [0.5] | u{i % 50} [0.5]" for i in range(n - 1)]
    parser = EarleyParser(parse_grammar("\n".join([*rules, f"N{n - 1} -> u0"])))
    # u_j begins N_i's sentences through N_i -> N_{i+1} t ... -> u_j: P(u_j ...) sums 0.5^(k+1)
    # over the k = i..n-1 (mod 50) that reach a u_j.
    distribution = parser.next_distribution([])
    expected_u1 = sum(0.5 ** (k + 1) for k in range(n - 1) if k % 50 == 1)
    assert distribution["u1"] == pytest.approx(expected_u1, abs=1e-12)
    assert parser.next_distribution(["u3"]) == pytest.approx(
        {**dict.fromkeys(distribution, 0.0), "t2": 1.0}
    )


def test_a_left_corner_cycle_of_probability_one_is_an_error_for_both_solvers():
    tables = ParserTables.from_grammar(parse_grammar("S -> A x [1.0]\nA -> S y [1.0] | b [0.0]"))
    for limit in (200, 0):
        original = left_corner.DENSE_LIMIT
        left_corner.DENSE_LIMIT = limit
        try:
            with pytest.raises(GrammarError, match="cycle of probability 1"):
                LeftCornerClosure(tables, [1.0, 1.0, 0.0])
        finally:
            left_corner.DENSE_LIMIT = original
