"""Import layers (STYLE.md): heavy libraries stay behind their modules; no eval/exec in the package."""

import ast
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


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


FILES = sorted(PKG.rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(PKG)) for p in FILES])
def test_heavy_libraries_stay_in_their_layer(path):
    rel = str(path.relative_to(PKG))
    for lib, allowed in ALLOWED.items():
        if lib in _imports(path):
            assert rel.startswith(allowed), f"{rel} imports {lib}; only {allowed} may"


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(PKG)) for p in FILES])
def test_no_eval_or_exec(path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            assert node.func.id not in ("eval", "exec"), f"{path}: {node.func.id}() call"
