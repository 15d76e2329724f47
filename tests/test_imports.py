"""No import cycles among the modules of the installed ``nonholo`` package (subpackages included).

The import graph is read from the source (AST), not by importing: every ``import`` and
``from … import`` statement counts, at module level or inside a function, under ``if
TYPE_CHECKING`` or not. An edge goes from the importing module to

- the module it names (``import a.b`` → ``a.b``; ``from a import b`` → ``a.b`` when that is a
  module, else ``a``, even when ``a`` is a package the importer belongs to: ``from . import
  name`` reads the package's attribute), and
- the packages that importing it runs first, i.e. the ancestors of that module that are not
  ancestors of the importer (``nonholo.studies`` importing ``nonholo.report.table`` also runs
  ``nonholo/report/__init__.py``; a module of ``nonholo.report`` importing a sibling does not).

Extension modules (``_native``) are nodes without edges (their imports are not in Python
source); modules outside the package are ignored.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import nonholo

Graph = dict[str, dict[str, list[str]]]  # module -> imported module -> ["file:line", ...]

_EXTENSIONS = (".so", ".pyd")


def _modules(package_dir: Path) -> dict[str, tuple[Path | None, bool]]:
    """Every module under ``package_dir``: dotted name -> (source file or None, is a package)."""
    root = package_dir.parent
    mods: dict[str, tuple[Path | None, bool]] = {}
    for path in sorted(package_dir.rglob("*")):
        if path.suffix == ".py":
            parts = list(path.relative_to(root).with_suffix("").parts)
            is_pkg = parts[-1] == "__init__"
            mods[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
        elif path.suffix in _EXTENSIONS:
            parts = [*path.parent.relative_to(root).parts, path.name.split(".")[0]]
            mods.setdefault(".".join(parts), (None, False))
    return mods


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def _imported(tree: ast.AST, package: list[str], mods: dict[str, object]) -> Iterator[tuple[str, int]]:
    """``(module named, line)`` of every import statement in ``tree``; ``package`` is the dotted
    package the relative imports start from."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                yield (sub if sub in mods else source), node.lineno


def import_graph(package_dir: Path) -> Graph:
    """The import graph of the package in ``package_dir`` (see the module docstring)."""
    mods = _modules(package_dir)
    graph: Graph = {m: {} for m in mods}
    for name, (path, is_pkg) in mods.items():
        if path is None:
            continue
        package = name.split(".") if is_pkg else name.split(".")[:-1]
        running = {*_ancestors(name), name}  # already being imported when ``name`` runs
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for target, line in _imported(tree, package, mods):
            if target not in mods or target == name:
                continue  # outside the package, or itself
            where = f"{path.relative_to(package_dir.parent).as_posix()}:{line}"
            runs_first = [a for a in _ancestors(target) if a in mods and a not in running]
            for module in [target, *runs_first]:
                lines = graph[name].setdefault(module, [])
                if where not in lines:
                    lines.append(where)
    return graph


def _components(graph: Graph) -> list[list[str]]:
    """The strongly connected components of ``graph`` (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _paths_back(graph: Graph, path: list[str], allowed: set[str]) -> Iterator[list[str]]:
    """Extensions of ``path`` through ``allowed`` modules that return to ``path[0]``."""
    for w in sorted(graph[path[-1]]):
        if w == path[0]:
            yield [*path, w]
        elif w in allowed and w not in path:
            yield from _paths_back(graph, [*path, w], allowed)


def cycles(graph: Graph) -> Iterator[list[str]]:
    """Every elementary cycle of ``graph`` as ``[a, b, ..., a]``, each once (from its least module)."""
    for comp in _components(graph):
        if len(comp) == 1 and comp[0] not in graph[comp[0]]:
            continue
        for start in comp:
            yield from _paths_back(graph, [start], {m for m in comp if m > start})


def describe(graph: Graph, cycle: list[str]) -> str:
    """A cycle with the import statements (file:line) of each of its edges."""
    steps = [f"{a} -> {b} ({', '.join(graph[a][b])})" for a, b in zip(cycle, cycle[1:])]
    return " ; ".join(steps)


def test_no_import_cycles() -> None:
    package_dir = Path(nonholo.__file__).resolve().parent
    graph = import_graph(package_dir)
    assert "nonholo.report" in graph and "nonholo.report.table" in graph  # subpackages are read
    found = [describe(graph, c) for c in cycles(graph)]
    assert not found, "import cycles:\n" + "\n".join(found)


def test_the_check_finds_cycles(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("def f():\n    from .a import g\n")  # function-level counts
    (pkg / "c.py").write_text("from .sub.leaf import x\n")  # runs pkg/sub/__init__.py first
    (pkg / "sub" / "__init__.py").write_text("from .user import y\n")
    (pkg / "sub" / "leaf.py").write_text("x = 1\n")
    (pkg / "sub" / "user.py").write_text("from ..c import z\nfrom . import leaf\n")
    graph = import_graph(pkg)
    assert graph["pkg.sub.user"] == {"pkg.c": ["pkg/sub/user.py:1"], "pkg.sub.leaf": ["pkg/sub/user.py:2"]}
    found = sorted(tuple(c) for c in cycles(graph))
    assert found == [
        ("pkg.a", "pkg.b", "pkg.a"),
        ("pkg.c", "pkg.sub", "pkg.sub.user", "pkg.c"),
    ]
    assert "pkg/b.py:2" in describe(graph, ["pkg.a", "pkg.b", "pkg.a"])
