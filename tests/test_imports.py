"""No import circles in the package, function-local imports included.

The graph is read from the source with ``ast`` (nothing is imported): every ``import`` and
``from ... import`` statement anywhere in a module, module level or inside a function or method,
relative imports resolved against the module's package, plus the import *strings* of lazy
registries (a string constant that names a module of the package, ``"pkg.mod"`` or
``"pkg.mod:attribute"``, as ``importlib.import_module`` is given): an import by name is an import.

Packages and their re-exporting ``__init__``: an edge goes to the module actually named.
``from pkg import sub`` is an edge to ``pkg.sub`` when ``sub`` is a submodule, else to ``pkg``
(its ``__init__``, where the name is defined or re-exported); ``import pkg.sub`` and
``from pkg.sub import x`` are edges to ``pkg.sub`` only. The implicit import of ``pkg/__init__``
that Python makes before any ``pkg.sub`` is not an edge: an ``__init__`` that re-exports its
submodules would otherwise form a circle with every submodule that imports a sibling, which Python
resolves (the package is in ``sys.modules`` before its submodules run). So an ``__init__`` is in a
circle only when a module imports a name *from the package itself* that the ``__init__`` gets from
that module (directly or through others) -- a real circle, which works only by import order.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "hydro2vessel"

PENDING: list = []   # circles allowed for a while (none)


def module_names(package: Path) -> dict[str, tuple[Path, bool]]:
    """{dotted name: (file, is a package __init__)} of every module under ``package``."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        out[".".join(parts)] = (path, is_package)
    return out


def _import_targets(node: ast.AST, base: str, modules) -> set[str]:
    if isinstance(node, ast.Import):
        return {alias.name for alias in node.names if alias.name in modules}
    if isinstance(node, ast.ImportFrom):
        if node.level:
            parts = base.split(".")[:len(base.split(".")) - (node.level - 1)]
            target = ".".join(parts + ([node.module] if node.module else []))
        else:
            target = node.module or ""
        found = set()
        for alias in node.names:
            sub = f"{target}.{alias.name}"
            if sub in modules:
                found.add(sub)
            elif target in modules:
                found.add(target)
        return found
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        name = node.value.split(":")[0]
        return {name} if name in modules and "." in name else set()
    return set()


def import_graph(package: Path) -> dict[str, set[str]]:
    """{module: modules it imports} within ``package`` (see the module docstring)."""
    modules = module_names(package)
    graph = {}
    for name, (path, is_package) in modules.items():
        base = name if is_package else name.rpartition(".")[0]
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        graph[name] = set().union(*(_import_targets(n, base, modules) for n in ast.walk(tree))) - {name}
    return graph


def tangles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected sets of more than one module (Tarjan): every module of a set reaches
    every other by imports."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    counter = 0

    def visit(v):
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(frozenset(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(graph)))
    try:
        for v in sorted(graph):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return found


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One circle per strongly connected set (a path from its first module back to it), sorted."""
    return sorted(one_circle(graph, component) for component in tangles(graph))


def one_circle(graph, component: frozenset[str]) -> list[str]:
    """A shortest path start -> ... -> start inside the component (breadth first)."""
    start = min(component)
    previous = {start: None}
    frontier = [start]
    while frontier:
        following = []
        for v in frontier:
            for w in sorted(graph[v] & component):
                if w == start:
                    path = [v]
                    while previous[path[-1]] is not None:
                        path.append(previous[path[-1]])
                    return [start, *reversed(path[:-1]), start] if len(path) > 1 else [start, v, start]
                if w not in previous:
                    previous[w] = v
                    following.append(w)
        frontier = following
    raise AssertionError(f"not strongly connected: {sorted(component)}")


def test_the_package_has_no_import_circles():
    graph = import_graph(PACKAGE)
    assert len(graph) > 100 and graph["hydro2vessel.simulation.api"]   # the walk found the package
    found = [c for c in tangles(graph) if c not in PENDING]
    assert not found, "import circles (function-local imports included):\n" + "\n".join(
        " -> ".join(one_circle(graph, c)) + f"   (modules in this tangle: {', '.join(sorted(c))})" for c in found)


def _write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root / "pkg"


def test_a_circle_through_a_function_local_import_is_found(tmp_path):
    """Negative control: a -> b at module level, b -> a inside a function (relative import), as the
    circles this test was written against were hidden."""
    pkg = _write(tmp_path, {"pkg/__init__.py": "", "pkg/a.py": "from .b import g\n",
                            "pkg/b.py": "def g():\n    from . import a\n    return a\n",
                            "pkg/c.py": "import pkg.a\n"})
    assert circles(import_graph(pkg)) == [["pkg.a", "pkg.b", "pkg.a"]]


def test_import_strings_and_package_reexports_are_edges_as_documented(tmp_path):
    """A lazy registry's import string is an edge; a name imported from a package is an edge to
    its __init__, which closes a circle when the __init__ gets that name from the importer (here
    through the registry); an __init__ that re-exports a submodule which a sibling imports forms
    none."""
    pkg = _write(tmp_path, {"pkg/__init__.py": "from .x import f\n",
                            "pkg/x.py": "REGISTRY = {'y': 'pkg.sub.y:run'}\ndef f():\n    pass\n",
                            "pkg/sub/__init__.py": "from .y import run\nfrom .z import h\n",
                            "pkg/sub/y.py": "def run():\n    from pkg import f\n",
                            "pkg/sub/z.py": "from . import y\nfrom pkg.sub.y import run as h\n"})
    graph = import_graph(pkg)
    assert graph == {"pkg": {"pkg.x"}, "pkg.x": {"pkg.sub.y"}, "pkg.sub": {"pkg.sub.y", "pkg.sub.z"},
                     "pkg.sub.y": {"pkg"}, "pkg.sub.z": {"pkg.sub.y"}}
    assert circles(graph) == [["pkg", "pkg.x", "pkg.sub.y", "pkg"]]
