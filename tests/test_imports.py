"""No import cycles among the project's Python packages: a module's imports (at its top and
inside its functions alike) are read with `ast`, and the graph of project-internal imports
must be acyclic, module by module, package by package (kb below planner_backend below api
below ontoplan) and room by room of the planner's package (its folders, and the modules at its
root each on its own). A cycle found is named in the failure, so it cannot come back unnoticed."""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

from kb.paths import ROOT

PACKAGES = ("kb", "planner_backend", "api", "ontoplan")


def module_files() -> dict[str, Path]:
    """Every module of the packages by dotted name (a package's `__init__.py` as the package)."""
    modules = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


def imported_names(tree: ast.Module, module: str, is_package: bool) -> set[str]:
    """The dotted names an import statement anywhere in `tree` may load (for `from a import b`
    both `a` and `a.b`: b may be a module)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")[:len(module.split(".")) - node.level + is_package]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module
            names.add(source)
            names.update(f"{source}.{alias.name}" for alias in node.names)
    return names


def import_graph() -> dict[str, set[str]]:
    """Module -> the project's modules it imports. Importing `a.b.c` runs `a` and `a.b` first,
    so those count too when they are modules of their own."""
    modules = module_files()
    graph = {}
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        targets = set()
        for name in imported_names(tree, module, path.name == "__init__.py"):
            parts = name.split(".")
            targets.update(".".join(parts[:i]) for i in range(1, len(parts) + 1)
                           if ".".join(parts[:i]) in modules)
        targets.discard(module)
        graph[module] = targets
    return graph


def cycle_in(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of `graph` (its nodes in order, the first repeated at the end), or None."""
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as exc:
        return exc.args[1]
    return None


def test_the_graph_sees_imports_inside_functions():
    """The walk is what the test relies on: a function-level import is an edge."""
    tree = ast.parse("def f():\n    from kb.scene import Scene\n")
    assert "kb.scene" in imported_names(tree, "kb.other", False)
    assert cycle_in({"a": {"b"}, "b": {"a"}}) in (["a", "b", "a"], ["b", "a", "b"])
    assert cycle_in({"a": {"b"}, "b": set()}) is None


def test_the_graph_holds_the_known_edges():
    """The graph is not empty by mistake: edges every reader of the code can see are in it."""
    graph = import_graph()
    assert "kb.engine" in graph["kb.local"]
    assert "planner_backend.jobs.plan_job" in graph["api.jobs"]  # an import inside a function
    assert "ontoplan.commands" in graph["ontoplan.cli"]


def test_no_import_cycle_between_modules():
    cycle = cycle_in(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_no_import_cycle_between_packages():
    packages = {package: set() for package in PACKAGES}
    for module, targets in import_graph().items():
        packages[module.split(".")[0]].update(t.split(".")[0] for t in targets)
    for package, targets in packages.items():
        targets.discard(package)
    cycle = cycle_in(packages)
    assert cycle is None, "import cycle between packages: " + " -> ".join(cycle)


def room_of(module: str) -> str:
    """The room of a module of planner_backend: its folder (`planner_backend.search`), or the
    module itself at the package's root (`planner_backend.plan`)."""
    parts = module.split(".")
    return ".".join(parts[:2])


def test_no_import_cycle_between_the_rooms_of_the_planner():
    rooms: dict[str, set[str]] = {}
    for module, targets in import_graph().items():
        if module.startswith("planner_backend."):
            room = rooms.setdefault(room_of(module), set())
            room.update(room_of(t) for t in targets if t.startswith("planner_backend."))
    assert {"planner_backend.search", "planner_backend.robots", "planner_backend.plan"} <= set(rooms)
    for room, targets in rooms.items():
        targets.discard(room)
    cycle = cycle_in(rooms)
    assert cycle is None, "import cycle between the planner's rooms: " + " -> ".join(cycle)
