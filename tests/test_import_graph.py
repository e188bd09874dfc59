"""No import cycles, and what the leaf layers may import: read from the source with ``ast``.

The graph has one node per module: every ``*.py`` under ``symdesign/``, and under
``codegen/`` as ``symdesign.codegen.*`` (how it is installed).  Its edges are every
import statement anywhere in a module -- at module level, inside functions, under
``if TYPE_CHECKING`` or ``try`` -- absolute and relative, with ``from pkg import name``
resolved to the submodule ``pkg.name`` when that is a module.  An import names one
module; the parent packages it initialises on the way are not edges (otherwise every
package that re-exports its submodules would be a cycle).

Examples
--------
>>> graph = build_graph(PACKAGE_ROOTS)
>>> "symdesign.codegen.render" in graph.edges["symdesign.codegen.generate"]
True
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Package name -> the folder that holds it in the checkout.
PACKAGE_ROOTS = {"symdesign": ROOT / "symdesign", "symdesign.codegen": ROOT / "codegen"}


@dataclass
class ImportGraph:
    """Modules, their files, and what each imports.

    Attributes
    ----------
    files : dict of str to Path
        Module name -> its source file.
    edges : dict of str to dict of str to int
        Importer -> {imported module: line of the first such import}, internal modules only.
    external : dict of str to dict of str to int
        Importer -> {top-level name of an imported outside package or module: line}.
    """

    files: dict[str, Path] = field(default_factory=dict)
    edges: dict[str, dict[str, int]] = field(default_factory=dict)
    external: dict[str, dict[str, int]] = field(default_factory=dict)


def module_files(roots: Mapping[str, Path]) -> dict[str, Path]:
    """Every module under ``roots`` (package name -> folder), by dotted name.

    Parameters
    ----------
    roots : mapping of str to Path
        Each package's name and the folder holding its ``__init__.py``.

    Returns
    -------
    dict of str to Path
        ``pkg/__init__.py`` is ``pkg``, ``pkg/a/b.py`` is ``pkg.a.b``.

    Raises
    ------
    ValueError
        If two files give the same module name.
    """
    files: dict[str, Path] = {}
    for package, folder in roots.items():
        for path in sorted(Path(folder).rglob("*.py")):
            rel = path.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"] if rel.name == "__init__" else list(rel.parts)
            name = ".".join([package, *parts])
            if name in files and files[name] != path:
                raise ValueError(f"{name} is both {files[name]} and {path}")
            files[name] = path
    return files


def _imports(tree: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node


def resolve(node: ast.Import | ast.ImportFrom, importer: str, is_package: bool,
            known: Mapping[str, object] | set[str]) -> list[str]:
    """The absolute module names one import statement names.

    Parameters
    ----------
    node : ast.Import or ast.ImportFrom
        The statement.
    importer : str
        The dotted name of the module it is in.
    is_package : bool
        Whether the importer is a package's ``__init__`` (``from . import x`` then means
        its own submodule ``x``).
    known : set of str
        The internal modules: ``from pkg import name`` is ``pkg.name`` when that is one.

    Returns
    -------
    list of str
        One name per imported module (``from pkg import a, b`` may give ``pkg.a`` and
        ``pkg.b``, or ``pkg`` when they are not modules).
    """
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if node.level:
        package = importer if is_package else importer.rpartition(".")[0]
        for _ in range(node.level - 1):
            package = package.rpartition(".")[0]
        base = f"{package}.{node.module}" if node.module else package
    else:
        base = node.module or ""
    out = []
    for alias in node.names:
        sub = f"{base}.{alias.name}"
        out.append(sub if alias.name != "*" and sub in known else base)
    return out


def build_graph(roots: Mapping[str, Path]) -> ImportGraph:
    """Parse every module under ``roots`` and collect its imports.

    Parameters
    ----------
    roots : mapping of str to Path
        Package name -> folder, as for :func:`module_files`.

    Returns
    -------
    ImportGraph
        Internal imports are resolved to the deepest module of the package that they
        name; anything else is recorded by its top-level name.
    """
    graph = ImportGraph(files=module_files(roots))
    known = set(graph.files)
    for name, path in graph.files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        edges: dict[str, int] = {}
        external: dict[str, int] = {}
        for node in _imports(tree):
            for target in resolve(node, name, path.name == "__init__.py", known):
                internal = target
                while internal and internal not in known:
                    internal = internal.rpartition(".")[0]
                if internal:
                    edges.setdefault(internal, node.lineno)
                else:
                    external.setdefault(target.partition(".")[0], node.lineno)
        graph.edges[name] = edges
        graph.external[name] = external
    return graph


def components(graph: ImportGraph) -> list[list[str]]:
    """The strongly connected components that hold a cycle (Tarjan's algorithm).

    Parameters
    ----------
    graph : ImportGraph
        The graph, as :func:`build_graph` builds it.

    Returns
    -------
    list of list of str
        Each component's modules, sorted; a module that imports itself is a component.
    """
    edges = _internal_edges(graph)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:          # iterative, so deep chains do not hit the recursion limit
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        work = [(v, iter(edges[v]))]
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == node:
                            break
                    if len(comp) > 1 or node in edges[node]:
                        found.append(sorted(comp))
            elif child not in index:
                index[child] = low[child] = len(index)
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(edges[child])))
            elif child in on_stack:
                low[node] = min(low[node], index[child])

    for v in edges:
        if v not in index:
            visit(v)
    return sorted(found)


def _internal_edges(graph: ImportGraph) -> dict[str, list[str]]:
    return {m: sorted(t for t in graph.edges.get(m, {}) if t in graph.files) for m in sorted(graph.files)}


def cycles(graph: ImportGraph) -> list[list[str]]:
    """One shortest cycle through the first module of every component of :func:`components`.

    Parameters
    ----------
    graph : ImportGraph
        The graph, as :func:`build_graph` builds it.

    Returns
    -------
    list of list of str
        Each cycle as ``[a, b, ..., a]``, in the order of the components; empty when the
        graph is acyclic.
    """
    edges = _internal_edges(graph)
    found = []
    for comp in components(graph):
        members = set(comp)
        start = comp[0]
        parent: dict[str, str] = {}
        queue = [start]
        cycle = None
        while queue and cycle is None:      # shortest path back to start, inside the component
            node = queue.pop(0)
            for child in edges[node]:
                if child == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(parent[path[-1]])
                    cycle = [start, *reversed(path[:-1]), start] if node != start else [start, start]
                    break
                if child in members and child not in parent and child != start:
                    parent[child] = node
                    queue.append(child)
        found.append(cycle)
    return found


def describe(graph: ImportGraph, cycle: list[str]) -> str:
    """``a -> b (a.py:12) -> a (b.py:40)``: a cycle with the line of each import."""
    steps = [cycle[0]]
    for a, b in zip(cycle, cycle[1:]):
        steps.append(f"{b} ({graph.files[a].name}:{graph.edges[a][b]})")
    return " -> ".join(steps)


def report(graph: ImportGraph) -> str:
    """Every component with a cycle: one cycle, then every import between its modules."""
    lines = []
    for comp, cycle in zip(components(graph), cycles(graph)):
        lines.append(f"cycle: {describe(graph, cycle)}")
        members = set(comp)
        for a in comp:
            for b in sorted(set(graph.edges[a]) & members):
                lines.append(f"    {a} -> {b} ({graph.files[a].name}:{graph.edges[a][b]})")
    return "\n".join(lines)


# ------------------------------------------------------------------ the builder, on tiny packages

def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return tmp_path


def test_a_cycle_through_a_function_level_import_is_found(tmp_path):
    root = _package(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/a.py": "from . import b\n",
        "pkg/b.py": "import os\n\n\ndef f():\n    from pkg.a import thing\n    return thing\n",
        "pkg/c.py": "from pkg import a\n",
    })
    graph = build_graph({"pkg": root / "pkg"})
    assert graph.edges["pkg.a"] == {"pkg.b": 1}
    assert graph.edges["pkg.b"] == {"pkg.a": 5}
    assert graph.external["pkg.b"] == {"os": 1}
    assert cycles(graph) == [["pkg.a", "pkg.b", "pkg.a"]]
    assert describe(graph, cycles(graph)[0]) == "pkg.a -> pkg.b (a.py:1) -> pkg.a (b.py:5)"


def test_relative_imports_and_names_that_are_not_modules_resolve(tmp_path):
    root = _package(tmp_path, {
        "pkg/__init__.py": "from . import sub\nfrom .sub import deep\n",
        "pkg/top.py": "VALUE = 1\n",
        "pkg/sub/__init__.py": "from .deep import f\nfrom .. import top\n",
        "pkg/sub/deep.py": "from ..top import VALUE\nfrom pkg.sub import *\nimport pkg.top as t\n",
        "pkg/sub/other.py": "from . import deep, missing\nfrom pkg import VALUE\nimport numpy.linalg\n",
    })
    graph = build_graph({"pkg": root / "pkg"})
    assert graph.edges["pkg"] == {"pkg.sub": 1, "pkg.sub.deep": 2}
    assert graph.edges["pkg.sub"] == {"pkg.sub.deep": 1, "pkg.top": 2}
    assert graph.edges["pkg.sub.deep"] == {"pkg.top": 1, "pkg.sub": 2}
    assert graph.edges["pkg.sub.other"] == {"pkg.sub.deep": 1, "pkg.sub": 1, "pkg": 2}
    assert graph.external["pkg.sub.other"] == {"numpy": 3}
    # pkg.sub -> pkg.sub.deep -> pkg.sub (the star import) is a cycle; pkg -> pkg.sub is not.
    assert cycles(graph) == [["pkg.sub", "pkg.sub.deep", "pkg.sub"]]


def test_a_second_root_is_mapped_under_its_installed_name(tmp_path):
    root = _package(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/low.py": "def f():\n    from pkg.gen.render import g\n",
        "gen/__init__.py": "",
        "gen/render.py": "from pkg import low\n\n\ndef g():\n    pass\n",
    })
    graph = build_graph({"pkg": root / "pkg", "pkg.gen": root / "gen"})
    assert set(graph.files) == {"pkg", "pkg.low", "pkg.gen", "pkg.gen.render"}
    assert cycles(graph) == [["pkg.gen.render", "pkg.low", "pkg.gen.render"]]


def test_an_acyclic_package_has_no_cycles(tmp_path):
    root = _package(tmp_path, {
        "pkg/__init__.py": "from pkg.a import f\n",
        "pkg/a.py": "from pkg import b\n\n\ndef f():\n    from pkg.b import g\n",
        "pkg/b.py": "import sys\n",
    })
    assert cycles(build_graph({"pkg": root / "pkg"})) == []


# ------------------------------------------------------------------ symdesign

GRAPH = build_graph(PACKAGE_ROOTS)


def test_the_graph_holds_every_module_of_both_folders():
    assert len(GRAPH.files) == (len(list((ROOT / "symdesign").rglob("*.py")))
                                + len(list((ROOT / "codegen").rglob("*.py"))))
    assert {"symdesign.codegen.render", "symdesign.cli.report",
            "symdesign.symbolic.plants.lugre"} <= set(GRAPH.files)
    # A function-level import (each command imports what it runs when it runs).
    assert "symdesign.studies.report" in GRAPH.edges["symdesign.cli.report"]


def test_there_are_no_import_cycles():
    found = components(GRAPH)
    assert found == [], "import cycles (each with every import inside its component):\n" + report(GRAPH)


# What a layer may import from outside symdesign, besides the standard library.
STDLIB = set(sys.stdlib_module_names) | {"__future__"}
ONLY = {
    # The numeric twin: numpy, scipy, python-control and symdesign.config / symdesign.errors.
    "symdesign.twin": ({"numpy", "scipy", "control"}, {"symdesign.config", "symdesign.errors"}),
    # Identification: numpy, scipy, Matplotlib (its figure) and the shared leaves.
    "symdesign.identify": ({"numpy", "scipy", "matplotlib"}, {"symdesign.errors", "symdesign.fileio"}),
    # The configuration: the standard library and symdesign.errors.
    "symdesign.config": (set(), {"symdesign.errors"}),
    # The shared leaves: the standard library only.
    "symdesign.errors": (set(), set()),
    "symdesign.jsonsafe": (set(), set()),
    # Safe writing: the standard library and the errors it raises.
    "symdesign.fileio": (set(), {"symdesign.errors"}),
}


def _inside(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


@pytest.mark.parametrize("package", sorted(ONLY))
def test_a_leaf_layer_imports_only_what_it_may(package):
    externals, internals = ONLY[package]
    bad = []
    for module in sorted(m for m in GRAPH.files if _inside(m, package)):
        for name, line in GRAPH.external[module].items():
            if name not in STDLIB and name not in externals:
                bad.append(f"{module} imports {name} ({GRAPH.files[module].name}:{line})")
        for target, line in GRAPH.edges[module].items():
            if not _inside(target, package) and not any(_inside(target, p) for p in internals):
                bad.append(f"{module} imports {target} ({GRAPH.files[module].name}:{line})")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("path", sorted((ROOT / "generated").glob("*.py")), ids=lambda p: p.name)
def test_a_committed_generated_module_imports_only_the_standard_library(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = {n.partition(".")[0] for node in _imports(tree)
             for n in resolve(node, path.stem, False, set()) if not getattr(node, "level", 0)}
    relative = [node.lineno for node in _imports(tree) if getattr(node, "level", 0)]
    assert not relative, f"relative imports at lines {relative}"
    assert names <= STDLIB, names - STDLIB
