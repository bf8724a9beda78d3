"""The shape of the tree: the floors experiments -> agents -> envs -> grammar / primitives, with
mpgrammar under them all; no arrow up or sideways, no import cycle, pure packages stay pure, and
agents/ holds the agent kinds and what they share, no study and no report.

Every ``import`` statement of every module counts, function-level ones included; only imports
under ``if TYPE_CHECKING:`` are left out (they never run). An edge goes to the module imported
(``from envs.registry import get_task`` -> ``envs.registry``; ``from envs import registry`` ->
``envs.registry``). The implicit import of a package's ``__init__`` when one of its submodules
is imported is not an edge: every package would otherwise be in a cycle with its submodules.
Entry-point strings (``"envs.tictactoe.env:TicTacToeTurnEnv"``) are resolved at run time by the
registries on purpose and are not imports.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mpgrammar", "grammar", "primitives", "envs", "agents", "experiments")
FLOORS = {"mpgrammar": 0, "grammar": 1, "primitives": 1, "envs": 2, "agents": 3, "experiments": 4}
"""A module may import its own package and the packages on lower floors only."""
PURE = ("grammar", "primitives")
SHARED_AGENT_SERVICES = {
    "agents.language": "an agent's language against a task's valid sentences, for every kind",
    "agents.twin_training": "training the PPO kinds in a task's physics-free twin",
}
"""The modules of agents/ that no agent kind's build or load reaches, and why they are there."""
STUDY_LIBRARIES = ("concurrent", "ray", "matplotlib")
"""What a study (a grid of jobs) or a report (tables and plots) imports and an agent does not."""
HEAVY = ("mujoco", "gymnasium", "torch", "stable_baselines3", "sb3_contrib")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {
        _module_name(path): path for package in PACKAGES for path in (ROOT / package).rglob("*.py")
    }


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imported(tree: ast.AST, module: str, is_package: bool) -> list[str]:
    """Every module name an import statement of ``tree`` names (absolute), in order."""
    names: list[str] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            names.append(prefix)
            names.extend(f"{prefix}.{alias.name}" for alias in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return names


def import_graph() -> dict[str, set[str]]:
    """Project module -> the project modules it imports."""
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        targets = _imported(tree, module, path.name == "__init__.py")
        graph[module] = {t for t in targets if t in modules and t != module}
    return graph


def external_imports(module: str) -> set[str]:
    """The top-level names of the non-project packages ``module`` imports."""
    path = _modules()[module]
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    return {name.split(".")[0] for name in _imported(tree, module, path.name == "__init__.py")}


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def connect(node: str) -> None:
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                connect(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            connect(node)
    return cycles


def test_the_cycle_finder_finds_a_cycle_hidden_in_a_function_body() -> None:
    source = "def f():\n    from a.b import c\n"
    assert _imported(ast.parse(source), "x", False) == ["a.b", "a.b.c"]
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []
    skipped = "if TYPE_CHECKING:\n    import a\nelse:\n    import b\n"
    assert _imported(ast.parse(skipped), "x", False) == ["b"]


def test_no_import_cycles_among_the_project_modules() -> None:
    assert find_cycles(import_graph()) == []


@pytest.mark.parametrize("package", PURE)
def test_pure_packages_import_no_other_package_and_no_heavy_library(package: str) -> None:
    graph = import_graph()
    allowed = (package, "mpgrammar")
    for module, targets in graph.items():
        if module.split(".")[0] != package:
            continue
        foreign = sorted(t for t in targets if t.split(".")[0] not in allowed)
        assert not foreign, f"{module} imports {foreign}"
        heavy = sorted(external_imports(module) & set(HEAVY))
        assert not heavy, f"{module} imports {heavy}"


def test_nothing_outside_experiments_imports_it() -> None:
    for module, targets in import_graph().items():
        if module.split(".")[0] != "experiments":
            assert not [t for t in targets if t.split(".")[0] == "experiments"], module


def floor_violations(graph: dict[str, set[str]]) -> list[str]:
    """Every arrow that runs up a floor or sideways between packages of one floor."""
    wrong = []
    for module, targets in sorted(graph.items()):
        package = module.split(".")[0]
        for target in sorted(targets):
            other = target.split(".")[0]
            if other != package and FLOORS[other] >= FLOORS[package]:
                wrong.append(f"{module} -> {target}")
    return wrong


def test_the_floor_checker_finds_an_arrow_up_and_one_sideways() -> None:
    graph = {"envs.a": {"agents.b", "grammar.c"}, "grammar.c": {"primitives.d"}, "agents.b": set()}
    assert floor_violations(graph) == ["envs.a -> agents.b", "grammar.c -> primitives.d"]
    assert floor_violations({"experiments.x": {"agents.y"}, "agents.y": {"mpgrammar.z"}}) == []


def test_every_arrow_runs_down_the_floors() -> None:
    """experiments -> agents -> envs -> grammar / primitives -> mpgrammar, never up or across."""
    graph = import_graph()
    assert {module.split(".")[0] for module in graph} == set(FLOORS)
    assert floor_violations(graph) == []


def _reached_by_the_agent_kinds(graph: dict[str, set[str]]) -> set[str]:
    """The modules of agents/ that the kinds' table uses: each kind's ``build`` and ``load``
    module and what they import, and the table itself."""
    from agents.registry import AGENT_KINDS

    roots = {"agents.registry"}
    for kind in AGENT_KINDS.values():
        roots |= {kind.build.partition(":")[0], kind.load.partition(":")[0]}
    reached: set[str] = set()
    stack = sorted(roots)
    while stack:
        module = stack.pop()
        if module not in reached:
            reached.add(module)
            stack += [t for t in graph.get(module, ()) if t.split(".")[0] == "agents"]
    return reached


def test_agents_holds_the_agent_kinds_and_what_they_share_no_study() -> None:
    """Every module of agents/ is an agent kind's, or imported by one, or a named shared service;
    none runs a grid of jobs or draws a report (the studies' part, in experiments/studies/)."""
    graph = import_graph()
    modules = {m for m in graph if m.split(".")[0] == "agents" and m != "agents"}
    others = modules - _reached_by_the_agent_kinds(graph)
    assert others == set(SHARED_AGENT_SERVICES), "neither an agent kind's nor shared"
    for module in sorted(modules):
        assert not external_imports(module) & set(STUDY_LIBRARIES), module
