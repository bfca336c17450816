"""Fingerprints of the code a cached result depends on: finer than the whole package, still safe.

A report run is reused when its key is unchanged; a figure is copied when its key is. Keying on
the SHA-256 of every source file of the package made any edit (a docstring in the report layer,
a CLI option) recompute every run. Here a key covers the *import closure* of the modules that
produce the result: starting from a few root modules, every ``workbench`` module they import —
at the top, inside functions (lazy imports), or name in a ``"workbench.x.y:function"`` string
(the controller registry's lazy targets) — is followed, and the bytes of all of them are hashed.
An edit outside the closure cannot change the result, because that code is never executed by
it; an edit inside changes the key.

- runs: :data:`RUN_ROOTS` (the simulation loop, scenarios, every registered controller);
- figures and per-run tables: the module that draws them (:func:`fingerprint` of its name).

The closure is computed from the source text (``ast``), once per process for unchanged files
(their size and modification time are checked on every call, so an edit in a long-running
``--watch`` process is seen).
"""

from __future__ import annotations

import ast
import hashlib
import re
from pathlib import Path
from typing import Iterable

PACKAGE = "workbench"

#: What a simulated run executes: the loop, the scenario and trajectory code, every controller.
RUN_ROOTS = ("workbench.simulate", "workbench.scenario", "workbench.controllers")

_TARGET = re.compile(r"^(workbench(?:\.[A-Za-z_]\w*)+)(?::[A-Za-z_]\w*)?$")
_parsed: dict[Path, tuple[tuple[int, int], frozenset[str]]] = {}
_prints: dict[tuple[tuple[str, ...], Path], tuple[tuple[tuple[Path, int, int], ...], str]] = {}


def _root() -> Path:
    return Path(__file__).resolve().parents[1]


def module_path(name: str, root: Path | None = None) -> Path | None:
    """The source file of the package module ``name`` (a package's ``__init__.py``), or None.

    Examples
    --------
    >>> module_path("workbench.report.keys").name, module_path("workbench.report").name, module_path("workbench.nope")
    ('keys.py', '__init__.py', None)
    """
    root = root or _root()
    parts = name.split(".")
    if parts[0] != PACKAGE:
        return None
    base = root.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _imports(path: Path, name: str) -> frozenset[str]:
    """Package modules named by ``path``'s imports (all of them, lazy ones included) and strings."""
    stat = path.stat()
    mark = (stat.st_size, stat.st_mtime_ns)
    hit = _parsed.get(path)
    if hit is not None and hit[0] == mark:
        return hit[1]
    tree = ast.parse(path.read_bytes(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                base = ".".join(up[:len(up) - node.level + 1] + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)      # "from workbench.x import y" may be a module
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and name != PACKAGE:
            # (the top package's strings are its PEP 562 table of public names, loaded only when a
            # user touches one; no module inside the package imports the top package: test_layers)
            m = _TARGET.match(node.value)
            if m:
                found.add(m.group(1))
    result = frozenset(f for f in found if f == PACKAGE or f.startswith(PACKAGE + "."))
    _parsed[path] = (mark, result)
    return result


REPORT = f"{PACKAGE}.report"


def closure(roots: Iterable[str], root: Path | None = None) -> list[Path]:
    """Source files of ``roots`` and every package module they reach (sorted), with the
    ``__init__.py`` of each package on the way (importing a module runs them)."""
    root = root or _root()
    seen: dict[str, Path] = {}
    todo = list(roots)
    # The report layer is presentation: code below it reaches it only through lazy drawing
    # methods (``Result.plot``), never while it simulates, so a closure of non-report roots
    # stops there (STYLE.md's layers; tests/test_layers.py keeps module-level imports one-way).
    above = () if any(r == REPORT or r.startswith(REPORT + ".") for r in todo) else (REPORT + ".",)
    while todo:
        name = todo.pop()
        if name in seen or (above and name.startswith(above)):
            continue
        path = module_path(name, root)
        if path is None:
            continue
        seen[name] = path
        parts = name.split(".")
        todo.extend(".".join(parts[:i]) for i in range(1, len(parts)))
        todo.extend(_imports(path, name))
    return sorted(set(seen.values()))


def _marks(paths: Iterable[Path]) -> tuple[tuple[Path, int, int], ...]:
    out = []
    for p in paths:
        try:
            st = p.stat()
        except OSError:
            return ()
        out.append((p, st.st_size, st.st_mtime_ns))
    return tuple(out)


def fingerprint(roots: Iterable[str], root: Path | None = None) -> str:
    """First 16 hex digits of the SHA-256 over the paths and bytes of :func:`closure` ``(roots)``.

    Remembered per process while no file of the closure changed size or modification time (an
    edit that adds an import changes the file that has it, so the closure is walked again)."""
    root = root or _root()
    roots = tuple(roots)
    hit = _prints.get((roots, root))
    if hit is not None and hit[0] and _marks(p for p, _, _ in hit[0]) == hit[0]:
        return hit[1]
    files = closure(roots, root)
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path.relative_to(root)).encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
    value = digest.hexdigest()[:16]
    _prints[(roots, root)] = (_marks(files), value)
    return value


def run_code() -> str:
    """Fingerprint of everything a simulated run executes (:data:`RUN_ROOTS`)."""
    return fingerprint(RUN_ROOTS)


def report_modules(root: Path | None = None) -> tuple[str, ...]:
    """Every module of the report layer (what draws a figure or writes a table of a report)."""
    root = root or _root()
    return tuple(sorted(f"{PACKAGE}.report.{p.stem}" for p in (root / "report").glob("*.py") if p.stem != "__init__"))


def report_code() -> str:
    """Fingerprint of the report layer and all it reaches: a figure's key includes it, so a change
    of drawing code redraws the figures but recomputes no run."""
    return fingerprint(report_modules())
