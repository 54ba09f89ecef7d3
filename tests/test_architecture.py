"""The package keeps the layer order of docs/architecture.md: no folder imports one above it, no module
import circle, at most 10 modules directly in ``pdr_lib/``, and nothing but ``studies/`` imports ``studies/``.

Imports are read with ``ast`` (every ``import`` and ``from … import`` anywhere in a module, including
those inside functions: an import deferred to call time is still a dependency). ``from pdr_lib.x import
y`` counts as importing the module ``pdr_lib.x.y`` when that is a module, else ``pdr_lib.x``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "pdr_lib"

#: Bottom to top: a module may import its own folder and the folders before it, never one after it.
#: ``pdr_lib`` is the package's own top-level modules (conventions, paths, progress, …).
LAYERS = ("pdr_lib", "signal", "io", "datasets", "simulate", "steps", "length", "heading", "track",
          "evaluation", "plots", "devices", "studies", "cli")
#: Entry points run the command line; they may import anything.
ENTRY_POINTS = {"pdr_lib.__main__"}
MAX_TOP_MODULES = 10

#: Known upside-down imports of today's code, kept until each is fixed (then its line goes; a fixed
#: one left here fails test_allow_lists_are_not_stale). Importer → imported.
ALLOWED_UPWARD: set = set()
#: Known import circles (each a set of modules), dodged today by imports inside functions.
ALLOWED_CYCLES: set = set()


def module_files(package: Path) -> dict[str, Path]:
    """Dotted name → file of every module under ``package`` (a package by its own name)."""
    found = {}
    for path in sorted(package.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's own modules that ``name`` imports."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    root = name.split(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == root}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != root:
                continue
            for alias in node.names:
                found.add(f"{target}.{alias.name}" if f"{target}.{alias.name}" in modules else target)
    return {m for m in found if m in modules and m != name}


def import_graph(package: Path) -> dict[str, set[str]]:
    modules = module_files(package)
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def folder_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and (PACKAGE / parts[1]).is_dir()) else parts[0]


def upward_imports(graph: dict[str, set[str]], layers=LAYERS, folder=folder_of) -> set[tuple[str, str]]:
    """(importer, imported) pairs where the imported module's folder comes after the importer's."""
    rank = {name: i for i, name in enumerate(layers)}
    return {(a, b) for a, targets in graph.items() if a not in ENTRY_POINTS for b in targets
            if rank[folder(b)] > rank[folder(a)]}


def cycles(graph: dict[str, set[str]]) -> set[frozenset[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], set()
    counter = 0
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.add(frozenset(component))
    return found


@pytest.fixture(scope="module")
def graph():
    return import_graph(PACKAGE)


def test_every_folder_has_a_layer():
    folders = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders - set(LAYERS) == set(), "a new folder needs its place in LAYERS and docs/architecture.md"


def test_no_folder_imports_one_above_it(graph):
    found = upward_imports(graph)
    assert found - ALLOWED_UPWARD == set()


def test_no_import_circle(graph):
    assert cycles(graph) - ALLOWED_CYCLES == set()


def test_allow_lists_are_not_stale(graph):
    # A fixed violation must leave the allow-list, so the list only ever shrinks.
    assert ALLOWED_UPWARD - upward_imports(graph) == set()
    assert ALLOWED_CYCLES - cycles(graph) == set()


def test_only_studies_import_studies(graph):
    outside = {(a, b) for a, targets in graph.items() for b in targets
               if folder_of(b) == "studies" and folder_of(a) != "studies"}
    assert outside - ALLOWED_UPWARD == set()


def test_at_most_ten_modules_at_the_top():
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(top) <= MAX_TOP_MODULES, top


def test_the_checks_see_an_upward_import_and_a_circle(tmp_path):
    # A tiny package with one import against the order (low → high) and a two-module circle.
    root = tmp_path / "pdr_lib"
    for folder in ("low", "high"):
        (root / folder).mkdir(parents=True)
        (root / folder / "__init__.py").write_text("")
    (root / "__init__.py").write_text("")
    (root / "low" / "a.py").write_text("def f():\n    from pdr_lib.high import b\n")
    (root / "high" / "b.py").write_text("from ..low import a\n")
    graph = import_graph(root)
    assert graph["pdr_lib.low.a"] == {"pdr_lib.high.b"} and graph["pdr_lib.high.b"] == {"pdr_lib.low.a"}
    found = upward_imports(graph, layers=("pdr_lib", "low", "high"), folder=lambda m: m.split(".")[1])
    assert found == {("pdr_lib.low.a", "pdr_lib.high.b")}
    assert cycles(graph) == {frozenset({"pdr_lib.low.a", "pdr_lib.high.b"})}
