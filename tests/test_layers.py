"""Import layers (STYLE.md, ARCHITECTURE.md): heavy libraries stay behind their modules; no
eval/exec; no import cycles between the package's modules (imports inside functions count); no
module imports the top package ``workbench``; no module imports another module's private name."""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "workbench"

#: library → the package paths allowed to import it at any level.
ALLOWED = {
    "skfuzzy": ("fuzzy/",),
    "control": ("mpc/", "stability.py", "stability_run.py", "bench/mpc.py", "iosys.py"),
    "matplotlib": ("report/",),
    "click": ("cli/",),
    "osqp": ("mpc/",),
    "dask": ("sweep/", "bench/sweep.py"),
    "distributed": ("sweep/", "bench/sweep.py"),
}

# Known violations owned by other work of this phase. Each entry is removed by the lead once the
# branch that ends it is merged; an entry that no longer matches anything fails
# test_allow_lists_hold_only_what_still_exists, so the lists can only shrink.

#: Import cycles (each a set of modules forming one strongly connected component, or part of one).
ALLOWED_CYCLES: list[frozenset[str]] = []

#: Modules that still import the top package ``workbench`` (fix: ``from workbench._version import
#: __version__``; for the package folder use ``Path(__file__)``).
ALLOWED_TOP_IMPORTS: set[str] = set()

#: (importing module, imported module, private name) still crossing a module boundary.
ALLOWED_PRIVATE: set[tuple[str, str, str]] = set()


def _name(path: Path) -> str:
    """Dotted module name of a file of the package (a package's ``__init__`` is the package)."""
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


FILES = sorted(PKG.rglob("*.py"))
MODULES = {_name(p): p for p in FILES}


def _is_package(module: str) -> bool:
    return MODULES.get(module, Path()).name == "__init__.py"


def _absolute(module: str, node: ast.ImportFrom) -> str:
    """The absolute module an ``ImportFrom`` names (relative imports resolved)."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if _is_package(module) else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _scan(module: str, path: Path) -> dict[str, list]:
    """Every executable import of a module, at any level: edges to package modules, imports of
    the top package, private names taken from other modules.

    Seen: ``import``, ``from … import`` (relative ones resolved) anywhere in the file, inside
    functions and ``if TYPE_CHECKING:`` blocks too (a circle of types is still a circle), and
    ``__import__`` / ``importlib.import_module`` of a constant name. Not seen: names computed at
    run time (an f-string, the ``"module:function"`` strings of the controller registry), which
    load plug-ins lazily by design."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: dict[str, list] = {"edges": [], "top": [], "private": []}
    aliases: dict[str, str] = {}   # local name → package module it is bound to
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "workbench":
                    out["top"].append(node.lineno)
                elif a.name.startswith("workbench."):
                    out["edges"].append((a.name, node.lineno))
                    if a.asname:
                        aliases[a.asname] = a.name
        elif isinstance(node, ast.ImportFrom):
            target = _absolute(module, node)
            if target != "workbench" and not target.startswith("workbench."):
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in MODULES:                      # from package import submodule
                    out["edges"].append((sub, node.lineno))
                    aliases[a.asname or a.name] = sub
                    if target == "workbench":
                        out["top"].append(node.lineno)
                    continue
                if target == "workbench":
                    out["top"].append(node.lineno)
                else:
                    out["edges"].append((target, node.lineno))
                if a.name.startswith("_") and not a.name.startswith("__") and target != module:
                    out["private"].append((target, a.name, node.lineno))
        elif (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
              and isinstance(node.args[0].value, str) and node.args[0].value.startswith("workbench.")
              and (isinstance(node.func, ast.Name) and node.func.id == "__import__"
                   or isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")):
            out["edges"].append((node.args[0].value, node.lineno))   # __import__("workbench.x"), import_module
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            out["private"].append((aliases[node.value.id], node.attr, node.lineno))
    return out


SCANS = {m: _scan(m, p) for m, p in MODULES.items()}


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = defaultdict(set)
    for module, scan in SCANS.items():
        for target, _ in scan["edges"]:
            if target in MODULES and target != module:
                graph[module].add(target)
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """Tarjan's algorithm (iterative): the components with more than one module.

    >>> sorted(sorted(c) for c in strongly_connected({"a": {"b"}, "b": {"a", "c"}, "c": set()}))
    [['a', 'b']]
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[frozenset[str]] = []
    counter = 0
    nodes = set(graph) | {t for ts in graph.values() for t in ts}
    for root in sorted(nodes):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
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
                comp = set()
                while True:
                    top = stack.pop()
                    on_stack.discard(top)
                    comp.add(top)
                    if top == node:
                        break
                if len(comp) > 1:
                    found.append(frozenset(comp))
    return found


def _cycle_path(graph: dict[str, set[str]], comp: frozenset[str]) -> str:
    """One concrete cycle inside a component, with the line of each import, for the message."""
    start = min(comp)
    prev: dict[str, str] = {}
    queue, seen = [start], {start}
    while queue:
        node = queue.pop(0)
        for child in sorted(graph.get(node, ())):
            if child == start:
                path = [start]
                while node != start:
                    path.append(node)
                    node = prev[node]
                path = [start] + path[1:][::-1] + [start]
                steps = []
                for a, b in zip(path, path[1:]):
                    line = next(ln for t, ln in SCANS[a]["edges"] if t == b)
                    steps.append(f"{a} (line {line})")
                return " → ".join(steps) + f" → {start}"
            if child in comp and child not in seen:
                seen.add(child)
                prev[child] = node
                queue.append(child)
    return ", ".join(sorted(comp))


def test_cycle_finder_sees_function_level_and_type_checking_imports(tmp_path):
    """results ↔ simulate was one of each: a type-only import one way, one inside a method back."""
    path = tmp_path / "m.py"
    path.write_text("def f():\n    from workbench.results import steps_frame\n    return steps_frame\n"
                    "if TYPE_CHECKING:\n    from workbench.simulate import simulate\n")
    scan = _scan("workbench.m", path)
    assert [t for t, _ in scan["edges"]] == ["workbench.results", "workbench.simulate"]


def test_scanner_sees_top_package_and_private_imports(tmp_path):
    """The checks below can fail: each kind of violation in a made-up module is found, with its line."""
    path = tmp_path / "m.py"
    path.write_text("import workbench\nfrom workbench import metrics\nfrom workbench.sweep.worker import _row\n"
                    "import workbench.sweep.worker as w\nw._row\nfrom ._version import __version__\n")
    scan = _scan("workbench.m", path)
    assert scan["top"] == [1, 2]
    assert sorted(scan["private"]) == [("workbench.sweep.worker", "_row", 3), ("workbench.sweep.worker", "_row", 5)]
    assert ("workbench._version", 6) in scan["edges"]     # a private *module* is the package's own business
    assert strongly_connected({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [frozenset("abc")]


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(PKG)) for p in FILES])
def test_heavy_libraries_stay_in_their_layer(path):
    rel = str(path.relative_to(PKG))
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    for lib, allowed in ALLOWED.items():
        if lib in names:
            assert rel.startswith(allowed), f"{rel} imports {lib}; only {allowed} may"


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(PKG)) for p in FILES])
def test_no_eval_or_exec(path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            assert node.func.id not in ("eval", "exec"), f"{path}: {node.func.id}() call"


def test_no_import_cycles():
    """Imports go one way: no strongly connected component of the import graph (imports inside
    functions and ``if TYPE_CHECKING:`` blocks included) except the allow-listed ones."""
    graph = _graph()
    new = [c for c in strongly_connected(graph) if not any(c <= allowed for allowed in ALLOWED_CYCLES)]
    assert not new, "import cycle(s):\n" + "\n".join(_cycle_path(graph, c) for c in new)


def test_results_and_simulate_import_one_way():
    """results holds and writes a Result; simulate makes one. results imports nothing of simulate."""
    graph = _graph()
    assert "workbench.results" in graph["workbench.simulate"]
    assert "workbench.simulate" not in graph["workbench.results"]


def test_no_module_imports_the_top_package():
    """``import workbench`` / ``from workbench import x`` inside the package would close a circle
    as soon as ``workbench/__init__.py`` re-exports the API."""
    found = [f"{m} (line {ln})" for m, s in SCANS.items() for ln in s["top"]
             if m not in ALLOWED_TOP_IMPORTS and m != "workbench"]
    assert not found, "imports the top package: " + ", ".join(found)


def test_no_module_imports_another_modules_private_name():
    found = [f"{m} (line {ln}): {target}.{name}" for m, s in SCANS.items() for target, name, ln in s["private"]
             if (m, target, name) not in ALLOWED_PRIVATE]
    assert not found, "private names crossing modules: " + "; ".join(found)


def test_allow_lists_hold_only_what_still_exists():
    """Each allow-listed violation still exists; one that was fixed must leave its list."""
    comps = strongly_connected(_graph())
    stale = [sorted(a) for a in ALLOWED_CYCLES if not any(c <= a for c in comps)]
    stale += [m for m in ALLOWED_TOP_IMPORTS if not SCANS.get(m, {"top": []})["top"]]
    present = {(m, t, n) for m, s in SCANS.items() for t, n, _ in s["private"]}
    stale += [p for p in ALLOWED_PRIVATE if p not in present]
    assert not stale, f"fixed, remove from the allow-list in tests/test_layers.py: {stale}"
