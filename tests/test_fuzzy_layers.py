"""The fuzzy package's imports go one way: no circle among its modules (lazy imports inside
functions included), and nothing of the robot, tracking, controllers or report is imported."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "workbench"
FUZZY = sorted((PKG / "fuzzy").glob("*.py"))


def imports(path: Path) -> set[str]:
    """Every ``workbench...`` module ``path`` imports, anywhere in it."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("workbench")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("workbench"):
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names if (PKG.parent / (node.module + "." + a.name).replace(".", "/")).with_suffix(".py").exists()}
    return out


def module(path: Path) -> str:
    return "workbench.fuzzy" + ("" if path.stem == "__init__" else f".{path.stem}")


def test_fuzzy_imports_nothing_of_the_robot() -> None:
    for path in FUZZY:
        bad = [m for m in imports(path) if (m.split(".") + [""])[1] in ("robot", "tracking", "controllers", "report", "simulate",
                                                              "scenario", "trajectory", "grading", "sweep", "cli")]
        assert not bad, f"{path.name} imports {bad}"


def test_no_import_circle_among_fuzzy_modules() -> None:
    graph = {module(p): {m for m in imports(p) if m.startswith("workbench.fuzzy.")} for p in FUZZY}
    state: dict[str, int] = {}

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            assert state.get(nxt) != 1, "import circle: " + " -> ".join(stack + [node, nxt])
            if nxt not in state:
                visit(nxt, stack + [node])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])


def test_the_file_format_imports_no_checks_fis_or_inference() -> None:
    deps = imports(PKG / "fuzzy" / "definition.py")
    assert not {m for m in deps if m.split(".")[-1] in ("checks", "fis", "inference", "io", "engines", "skfuzzy")}, deps
