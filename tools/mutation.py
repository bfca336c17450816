"""Mutation testing of the workbench's core modules with mutmut, one module at a time.

    python tools/mutation.py                      # every core module (see pyproject.toml)
    python tools/mutation.py -m kinematics        # one module (repeat -m for more)
    python tools/mutation.py --rev a75285e        # the same, on the code and tests of a commit
    python tools/mutation.py --list               # the modules and their focused tests

Each module of ``[tool.workbench.mutation.modules]`` in ``pyproject.toml`` names its source file
and a focused test selection (test files and the module's own doctests). For each module the
script copies the project into ``.mutation/<tag>/<module>/`` (``<tag>`` is ``worktree`` or the
revision), writes a ``[tool.mutmut]`` table that mutates that one file and runs that selection,
and runs ``mutmut run`` there; mutmut forks one child per mutant and runs only the tests of the
selection that call the mutated function, fastest first, stopping at the first failure. The
score is killed / total, where "killed" includes timeouts and mutants no test covers count as
survivors. Every surviving mutant is printed as a diff (by name only with ``--quiet``);
``docs/testing.md`` lists the accepted
(equivalent) survivors with the reason each cannot be killed.

The summary of a run is written to ``.mutation/<tag>/summary.json``. Not part of CI's default
run: a whole pass takes the better part of an hour on two cores.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: mutmut's result words → our three classes.
KILLED = {"killed", "timeout", "caught by type check", "segfault"}
SURVIVED = {"survived", "no tests"}


def load_config(pyproject: Path) -> dict:
    """The ``[tool.workbench.mutation]`` table of ``pyproject``."""
    data = tomllib.loads(pyproject.read_text(encoding="utf-8"))
    try:
        return data["tool"]["workbench"]["mutation"]
    except KeyError:
        sys.exit(f"error: {pyproject}: tool.workbench.mutation: required table is missing")


def toml_list(values: list[str]) -> str:
    return "[" + ", ".join(json.dumps(v) for v in values) + "]"


def export_tree(rev: str | None, dest: Path, copy: list[str]) -> None:
    """The project files of ``copy`` at ``rev`` (or of the work tree) into ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    if rev is None:
        for name in copy:
            src = ROOT / name
            if src.is_dir():
                shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
            elif src.exists():
                shutil.copy2(src, dest / name)
        return
    with tempfile.TemporaryFile() as fh:
        subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev, *copy], stdout=fh, check=True)
        fh.seek(0)
        with tarfile.open(fileobj=fh) as tar:
            tar.extractall(dest, filter="data")


def prepare(module: str, spec: dict, cfg: dict, rev: str | None, work: Path) -> list[str]:
    """A fresh copy of the project in ``work`` configured to mutate ``module``; returns the
    focused tests that exist there."""
    if work.exists():
        shutil.rmtree(work)
    copy = list(dict.fromkeys(["pyproject.toml", "workbench", "tests", *cfg.get("also_copy", [])]))
    export_tree(rev, work, copy)
    source = spec["source"]
    if not (work / source).exists():
        sys.exit(f"error: {module}: source {source} does not exist at {rev or 'the work tree'}")
    tests = [t for t in spec["tests"] if t.startswith("-") or (work / t.split("::")[0]).exists()]
    pyproject = work / "pyproject.toml"
    text = pyproject.read_text(encoding="utf-8")
    if "[tool.mutmut]" in text:   # a project's own table would shadow ours
        text = text.split("[tool.mutmut]")[0]
    text += "\n[tool.mutmut]\n" + "\n".join([
        'source_paths = ["workbench/"]',
        f"only_mutate = {toml_list([source])}",
        f"pytest_add_cli_args_test_selection = {toml_list(tests)}",
        f"pytest_add_cli_args = {toml_list(cfg.get('pytest_args', []))}",
        f"also_copy = {toml_list([c for c in cfg.get('also_copy', []) if (work / c).exists()])}",
        f"timeout_multiplier = {float(cfg.get('timeout_multiplier', 15.0))}",
        "use_git_change_detection = false",
        *(f"{k} = {json.dumps(v)}" for k, v in spec.get("mutmut", {}).items()),   # per-module mutmut settings
    ]) + "\n"
    pyproject.write_text(text, encoding="utf-8")
    return tests


def mutmut(work: Path, *args: str, log: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``python -m mutmut ARGS`` in ``work`` with the copy, not an installed workbench, importable."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MUTANT_UNDER_TEST")}
    env["PYTHONWARNINGS"] = "ignore::DeprecationWarning"
    if log is None:
        return subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=work, env=env, text=True,
                              capture_output=True)
    with open(log, "w", encoding="utf-8") as fh:
        return subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=work, env=env, text=True,
                              stdout=fh, stderr=subprocess.STDOUT)


def results(work: Path) -> dict[str, str]:
    """Mutant name → mutmut's word for its result."""
    out = mutmut(work, "results", "--all", "true")
    found = {}
    for line in out.stdout.splitlines():
        name, sep, status = line.strip().rpartition(": ")
        if sep and name.startswith("workbench."):
            found[name] = status
    return found


def run_module(module: str, spec: dict, cfg: dict, rev: str | None, base: Path, jobs: int, show: bool) -> dict:
    work = base / module
    tests = prepare(module, spec, cfg, rev, work)
    print(f"== {module}: {spec['source']} against {len(tests)} test selection(s)", flush=True)
    t0 = time.perf_counter()
    proc = mutmut(work, "run", "--max-children", str(jobs), log=base / f"{module}.log")
    wall = time.perf_counter() - t0
    status = results(work)
    if proc.returncode != 0 and not status:
        print(f"   mutmut failed (exit {proc.returncode}); see {base / f'{module}.log'}", flush=True)
        return {"module": module, "error": f"mutmut exit {proc.returncode}", "wall_s": wall}
    killed = sorted(n for n, s in status.items() if s in KILLED)
    survived = sorted(n for n, s in status.items() if s in SURVIVED)
    other = sorted(n for n, s in status.items() if s not in KILLED | SURVIVED)
    total = len(status)
    score = len(killed) / total if total else float("nan")
    print(f"   {len(killed)}/{total} killed ({100 * score:.1f} %), {len(survived)} survived, "
          f"{len(other)} other, {wall:.0f} s", flush=True)
    entry = {"module": module, "source": spec["source"], "tests": tests, "total": total, "killed": len(killed),
             "survived": survived, "other": {n: status[n] for n in other}, "score": score, "wall_s": round(wall, 1),
             "diffs": {}}
    if show:   # one `mutmut show` per survivor: seconds each, so --quiet skips them
        for name in survived + other:
            diff = mutmut(work, "show", name).stdout
            entry["diffs"][name] = diff
            print(f"   [{status[name]}] {diff}", flush=True)
    return entry


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-m", "--module", action="append", default=[], help="only this module (repeatable)")
    parser.add_argument("--rev", help="measure the code and tests of this git revision instead of the work tree")
    parser.add_argument("-j", "--jobs", type=int, default=2, help="mutants tested at once (default 2)")
    parser.add_argument("--list", action="store_true", help="list the modules and their focused tests")
    parser.add_argument("--quiet", action="store_true", help="list surviving mutants by name only (no diffs; "
                                                             "see them with `python -m mutmut show NAME` in the module's folder)")
    args = parser.parse_args(argv)
    cfg = load_config(ROOT / "pyproject.toml")
    modules: dict[str, dict] = cfg["modules"]
    if args.list:
        for name, spec in modules.items():
            print(f"{name:16s} {spec['source']}\n{'':16s} tests: {' '.join(spec['tests'])}")
        return 0
    unknown = [m for m in args.module if m not in modules]
    if unknown:
        print(f"error: argument --module: unknown module {', '.join(map(repr, unknown))}; valid: "
              f"{', '.join(modules)}", file=sys.stderr)
        return 2
    if args.jobs < 1:
        print("error: argument --jobs: must be >= 1", file=sys.stderr)
        return 2
    tag = args.rev or "worktree"
    base = ROOT / ".mutation" / tag.replace("/", "_")
    base.mkdir(parents=True, exist_ok=True)
    summary_path = base / "summary.json"
    summary = json.loads(summary_path.read_text(encoding="utf-8")) if summary_path.exists() else {}
    for name in args.module or list(modules):
        summary[name] = run_module(name, modules[name], cfg, args.rev, base, args.jobs, not args.quiet)
        tmp = summary_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n", encoding="utf-8")
        tmp.replace(summary_path)
    print(f"\n{'module':16s} {'killed':>7s} {'total':>6s} {'score':>7s}")
    for name in args.module or list(modules):
        e = summary[name]
        if "error" in e:
            print(f"{name:16s} {e['error']}")
        else:
            print(f"{name:16s} {e['killed']:7d} {e['total']:6d} {100 * e['score']:6.1f} %")
    print(f"summary: {summary_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
