"""The package's layout: no import cycles, no reaching into another package's private names.

The module graph is read with :mod:`ast` from the source, so the test sees every
import, including the ones inside functions (a function-local import still
couples two modules and only hides a cycle).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "toolbox"


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _resolve(module: str, is_pkg: bool, level: int, target: str | None) -> str:
    if level == 0:
        return target or ""
    base = module.split(".")
    if not is_pkg:
        base = base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in ROOT.rglob("*.py")}


def _imports(modules: dict[str, Path]):
    """(importer, imported module, imported names) for every import inside toolbox."""
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.startswith("toolbox"):
                        yield name, alias.name, ()
            elif isinstance(node, ast.ImportFrom):
                target = _resolve(name, _is_package(path), node.level, node.module)
                if not target.startswith("toolbox"):
                    continue
                names = tuple(a.name for a in node.names)
                # `from . import chapter3` imports a module, not a name
                subs = [n for n in names if f"{target}.{n}" in modules]
                for s in subs:
                    yield name, f"{target}.{s}", ()
                rest = tuple(n for n in names if n not in subs)
                if rest or not subs:
                    yield name, target, rest


def _package(module: str) -> str:
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else parts[0]


def _graph():
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for src, dst, _ in _imports(modules):
        while dst not in modules and "." in dst:
            dst = dst.rsplit(".", 1)[0]
        if dst in modules and dst != src:
            graph[src].add(dst)
    return graph


def _cycles(graph):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    import sys

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10_000))
    try:
        for v in sorted(graph):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return out


def _is_parent_package_init(src: str, dst: str) -> bool:
    """A package's ``__init__`` importing its own submodules is not a cycle worth reporting."""
    return dst.startswith(src + ".")


def test_no_import_cycles():
    graph = _graph()
    # a package __init__ re-exporting its children is a tree edge, not a design cycle
    pruned = {v: {w for w in ws if not _is_parent_package_init(v, w)} for v, ws in graph.items()}
    cycles = _cycles(pruned)
    assert cycles == [], f"import cycles: {cycles}"


def test_no_cross_package_private_imports():
    modules = _modules()
    bad = []
    for src, dst, names in _imports(modules):
        private_module = any(p.startswith("_") and p != "__init__" for p in dst.split(".")[1:])
        same_package = _package(src) == _package(dst)
        if same_package:
            continue
        if private_module:
            bad.append(f"{src} imports private module {dst}")
        bad += [f"{src} imports {dst}.{n}" for n in names if n.startswith("_") and not n.startswith("__")]
    assert bad == [], "cross-package private imports:\n" + "\n".join(sorted(set(bad)))


def test_the_graph_sees_known_edges():
    # the reader must find real imports, or the two tests above could not fail
    graph = _graph()
    assert "toolbox.errors" in graph["toolbox.scenario"]
    assert "toolbox.attitude.dynamics" in graph["toolbox.scenario"]
    # function-local imports count too: the scenario module imports the simulator inside a function
    assert "toolbox.sim.simulate" in graph["toolbox.scenario"]
    # and a cycle finder that finds a planted cycle
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": set()}) == [["a", "b"]]


#: a module longer than this mixes roles; split it by role (data, kernel, parser, analysis, plots)
MAX_LINES = 620


def test_modules_stay_small():
    long = {str(p.relative_to(ROOT.parent)): n for p in ROOT.rglob("*.py")
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert long == {}, f"modules over {MAX_LINES} lines: {long}"
