"""Mutation testing of the workbench's core modules with mutmut, one module at a time.

    python tools/mutation.py                      # every core module (tools/mutation.toml)
    python tools/mutation.py -m kinematics        # one module (repeat -m for more)
    python tools/mutation.py --rev a75285e        # the same, on the code and tests of a commit
    python tools/mutation.py --list               # the modules and their focused tests
    python tools/mutation.py --table              # the scores of the last runs, as a Markdown table
    python tools/mutation.py -m metrics --survivors   # only the last run's survivors again (after new tests)
    python tools/mutation.py -m metrics --names '*x_mean__mutmut_1?'   # chosen mutants again

Each module of ``[modules]`` in ``tools/mutation.toml`` names its source file and a focused test
selection (test files or globs of them, node ids, the module itself for its doctests). For each
module the script copies the project into ``.mutation/<tag>/<module>/`` (``<tag>`` is
``worktree`` or the revision), writes a ``[tool.mutmut]`` table that mutates that one file and
runs that selection, and runs ``mutmut run`` there; mutmut forks one child per mutant and runs
only the tests of the selection that call the mutated function, fastest first, stopping at the
first failure. The score is killed / total; mutants no test covers count as survivors. A mutant
whose tests ran past mutmut's time limit is tested again on its own, and counts as killed only if
it times out again (a mutant that makes a test loop forever is caught by the limit; on a loaded
machine a slow but passing test also hits it, and such a mutant is a survivor, not a kill). The
confirmed timeouts are listed in the summary and printed with the score.

Every surviving mutant is either listed as equivalent in ``tools/mutation.toml`` (the function,
the mutated line and the reason no test can tell it from the original) or printed as
*unexplained*, with its diff (``--quiet``: its mutated line only). ``--suggest`` prints a
``[[modules.M.equivalent]]`` entry per unexplained survivor, to fill in with the reason once it is
shown to be equivalent. Equivalent entries that match no survivor any more are reported as stale.

The summary of a run (scores, survivors with their diffs, wall time, commit, load) is written to
``.mutation/<tag>/summary.json``. Not part of CI's default run: a whole pass takes hours on two
shared cores; one module takes one to twenty minutes.
"""

from __future__ import annotations

import argparse
import ast
import datetime
import difflib
import fnmatch
import glob
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
import tomllib
from pathlib import Path
from typing import NoReturn

ROOT = Path(__file__).resolve().parents[1]
CONFIG = Path(__file__).with_suffix(".toml")

#: mutmut's result words → our classes.
KILLED = {"killed", "caught by type check", "segfault"}
#: mutmut's word for a mutant whose tests hit the time limit: tested again, killed if it repeats.
TIMEOUT = "timeout"
SURVIVED = {"survived", "no tests"}
_MUTANT = re.compile(r"^(?P<func>.+)__mutmut_(?P<n>\d+|orig)$")


def fail(message: str) -> NoReturn:
    """One line on stderr and exit status 2."""
    print(f"error: {message}", file=sys.stderr)
    sys.exit(2)


def load_config(path: Path = CONFIG) -> dict:
    """The mutation configuration (``tools/mutation.toml``), with its module tables checked."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        fail(f"{path}: {exc}")
    modules = data.get("modules")
    if not isinstance(modules, dict) or not modules:
        fail(f"{path}: modules: required table is missing")
    for name, spec in modules.items():
        for key in ("source", "tests"):
            if key not in spec:
                fail(f"{path}: modules.{name}.{key}: required")
        for i, eq in enumerate(spec.get("equivalent", [])):
            missing = [k for k in ("function", "change", "reason") if not str(eq.get(k, "")).strip()]
            if missing:
                fail(f"{path}: modules.{name}.equivalent[{i}]: {', '.join(missing)} required")
    return data


def toml_list(values: list[str]) -> str:
    return "[" + ", ".join(json.dumps(v) for v in values) + "]"


def git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True).stdout.strip()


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
    present = [c for c in copy if subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", f"{rev}:{c}"],
                                                 capture_output=True).returncode == 0]
    with tempfile.TemporaryFile() as fh:
        subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev, *present], stdout=fh, check=True)
        fh.seek(0)
        with tarfile.open(fileobj=fh) as tar:
            tar.extractall(dest, filter="data")


def select_tests(patterns: list[str], work: Path) -> list[str]:
    """The entries of ``patterns`` that exist in ``work``: globs expanded (sorted), node ids and
    files kept when their file exists, options (``-k …``) kept as they are."""
    out: list[str] = []
    for p in patterns:
        if p.startswith("-"):
            out.append(p)
        elif any(ch in p for ch in "*?["):
            out += sorted(str(Path(f).relative_to(work)) for f in glob.glob(str(work / p)))
        elif (work / p.split("::")[0]).exists():
            out.append(p)
    return list(dict.fromkeys(out))


def prepare(module: str, spec: dict, cfg: dict, rev: str | None, work: Path) -> list[str] | None:
    """A fresh copy of the project in ``work`` configured to mutate ``module``; returns the
    focused tests that exist there, or None when the source does not exist at ``rev``."""
    if work.exists():
        shutil.rmtree(work)
    copy = list(dict.fromkeys(["pyproject.toml", "workbench", "tests", *cfg.get("also_copy", [])]))
    export_tree(rev, work, copy)
    source = spec["source"]
    if not (work / source).exists():
        return None
    tests = select_tests(spec["tests"], work)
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


def function_of(mutant: str) -> str:
    """``workbench.m.x_f__mutmut_3`` → ``f``; ``workbench.m.xǁCǁg__mutmut_1`` → ``C.g``."""
    last = mutant.rsplit(".", 1)[-1]
    m = _MUTANT.match(last)
    func = m.group("func") if m else last
    if func.startswith("xǁ"):
        return ".".join(func[2:].split("ǁ"))
    return func.removeprefix("x_")


def mutant_diffs(work: Path, source: str, names: list[str]) -> dict[str, str]:
    """The unified diff of each mutant in ``names`` against its original function, read from the
    mutated copy mutmut writes (``mutants/<source>``): the same text ``mutmut show`` prints,
    without one mutmut start per mutant."""
    path = work / "mutants" / source
    if not names or not path.exists():
        return {}
    text = path.read_text(encoding="utf-8")
    funcs: dict[str, str] = {}
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _MUTANT.match(node.name):
            lines = text.splitlines()[node.lineno - 1:node.end_lineno]
            indent = len(lines[0]) - len(lines[0].lstrip())
            funcs[node.name] = "".join(line[indent:] + "\n" for line in lines)   # the last line too
    module = source.removesuffix(".py").replace("/", ".")
    out = {}
    for name in names:
        short = name.removeprefix(module + ".")
        m = _MUTANT.match(short)
        if not m or short not in funcs or f"{m.group('func')}__mutmut_orig" not in funcs:
            continue
        orig = funcs[f"{m.group('func')}__mutmut_orig"].replace("__mutmut_orig", "", 1)
        mutated = funcs[short].replace(f"__mutmut_{m.group('n')}", "", 1)
        out[name] = "".join(difflib.unified_diff(orig.splitlines(True), mutated.splitlines(True), source, source, n=1))
    return out


def change_of(diff: str) -> str:
    """The mutated line(s) of a diff, stripped and joined by " / " (how equivalents are named)."""
    return " / ".join(line[1:].strip() for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++"))


def classify(survived: list[str], diffs: dict[str, str], spec: dict) -> tuple[dict[str, str], list[str], list[dict]]:
    """(survivor → reason for the equivalent ones, unexplained survivors, stale equivalent entries)."""
    entries = spec.get("equivalent", [])
    used = [False] * len(entries)
    equivalent: dict[str, str] = {}
    for name in survived:
        func, change = function_of(name), change_of(diffs.get(name, ""))
        for i, eq in enumerate(entries):
            if eq["function"] == func and " ".join(eq["change"].split()) == " ".join(change.split()):
                equivalent[name] = eq["reason"]
                used[i] = True
                break
    unexplained = [n for n in survived if n not in equivalent]
    return equivalent, unexplained, [e for e, u in zip(entries, used) if not u]


def revision(rev: str | None) -> dict:  # type: ignore[return]
    """The commit measured and whether the work tree differed from it."""
    try:
        if rev is not None:
            return {"commit": git("rev-parse", f"{rev}^{{commit}}"), "dirty": False}
        return {"commit": git("rev-parse", "HEAD"), "dirty": bool(git("status", "--porcelain", "--", "workbench", "tests"))}
    except subprocess.CalledProcessError:
        fail(f"argument --rev: {rev!r} is not a commit of {ROOT}")


def rerunnable(previous: dict | None, sha: str, names: list[str] | None = None) -> list[str] | None:
    """The mutants of ``previous`` to test again — its survivors and unfinished mutants, or with
    ``names`` (globs) every mutant of the run whose name matches —, or None when ``previous`` is no
    complete run of this same source (mutant names would not match)."""
    if not previous or "survived" not in previous or previous.get("source_sha256") != sha:
        return None
    if names:
        everyone = previous.get("killed_names", []) + previous["survived"] + list(previous.get("other", {}))
        return sorted(n for n in everyone if any(fnmatch.fnmatchcase(n, g) for g in names))
    return sorted(previous["survived"] + list(previous.get("other", {})))


def tally(status: dict[str, str], previous: dict | None = None) -> tuple[list[str], list[str], list[str], int, int]:
    """(killed, survived, other, killed count, total) of a run whose results are ``status``; with
    ``previous`` (the entry of the run whose mutants ``status`` re-tests) the mutants not re-tested
    keep that run's result: by name when it recorded them, else as its killed count."""
    def kind(s: str) -> str:
        return "killed" if s in KILLED else "survived" if s in SURVIVED else "other"

    carried = 0
    result = {n: kind(s) for n, s in status.items()}
    if previous is not None and "killed_names" in previous:
        result = {**{n: "killed" for n in previous["killed_names"]}, **{n: "survived" for n in previous["survived"]},
                  **{n: "other" for n in previous.get("other", {})}, **result}
    elif previous is not None:
        carried = previous["killed"]
    groups = {k: sorted(n for n, v in result.items() if v == k) for k in ("killed", "survived", "other")}
    total = previous["total"] if previous is not None else len(status)
    return groups["killed"], groups["survived"], groups["other"], carried + len(groups["killed"]), total


def run_module(module: str, spec: dict, cfg: dict, rev: str | None, base: Path, jobs: int, quiet: bool,
               previous: dict | None = None, names: list[str] | None = None) -> dict:
    """Measure ``module``; with ``previous`` (its last entry) test only that run's survivors (or,
    with ``names``, its mutants matching those globs) again when the source is unchanged, the
    others keeping their result."""
    work = base / module
    if previous and "source_sha256" not in previous and (work / spec["source"]).is_file():
        # a run before hashes were kept: its copy of the source is still there to hash
        previous = {**previous, "source_sha256": hashlib.sha256((work / spec["source"]).read_bytes()).hexdigest()}
    tests = prepare(module, spec, cfg, rev, work)
    if tests is None:
        print(f"== {module}: {spec['source']} does not exist at {rev or 'the work tree'}", flush=True)
        return {"module": module, "source": spec["source"], "absent": True}
    sha = hashlib.sha256((work / spec["source"]).read_bytes()).hexdigest()
    again = rerunnable(previous, sha, names) if previous is not None else None
    if names and (again is None or not previous or "killed_names" not in previous):
        print(f"   {module}: --names needs an earlier complete run of this source that recorded its mutants' "
              "names (runs since 15 Dec 2026, 21:00 UTC); run the module in full first", flush=True)
        return previous or {"module": module, "error": "no run to re-test by name", "wall_s": 0.0}
    if previous is not None and again is None:
        print(f"   {module}: no earlier complete run of this source; measuring every mutant", flush=True)
    if again is not None and not again:   # mutmut run with no names would run every mutant
        print(f"   {module}: no mutant of the earlier run to test again"
              + (f" matches {', '.join(names)}" if names else " (it left no survivor)"), flush=True)
        return previous or {}
    print(f"== {module}: {spec['source']} against {len(tests)} test selection(s)"
          + (f", {len(again)} mutant(s) of the earlier run only" if again is not None else ""), flush=True)
    load = os.getloadavg()[0]
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    measured = revision(rev)   # the commit copied, taken now: commits made during the run are not in it
    t0 = time.perf_counter()
    proc = mutmut(work, "run", "--max-children", str(jobs), *(again or []), log=base / f"{module}.log")
    wall = time.perf_counter() - t0
    status = results(work)
    if proc.returncode != 0 and not status:
        print(f"   mutmut failed (exit {proc.returncode}); see {base / f'{module}.log'}", flush=True)
        return {"module": module, "error": f"mutmut exit {proc.returncode}", "wall_s": round(wall, 1)}
    if again is not None:
        status = {n: status.get(n, "not checked") for n in again}
    timeouts = sorted(n for n, s in status.items() if s == TIMEOUT)
    if timeouts:
        print(f"   {len(timeouts)} timeout(s): testing each again on its own", flush=True)
        mutmut(work, "run", "--max-children", "1", *timeouts, log=base / f"{module}.timeouts.log")
        retest = results(work)
        status.update({n: "killed" if retest.get(n) == TIMEOUT else retest.get(n, "not checked") for n in timeouts})
        timeouts = [n for n in timeouts if retest.get(n) == TIMEOUT]
    if again is not None and previous:
        timeouts = sorted(set(previous.get("timeouts", [])) - set(again) | set(timeouts))
    killed, survived, other, killed_count, total = tally(status, previous if again is not None else None)
    diffs = mutant_diffs(work, spec["source"], survived + other)
    equivalent, unexplained, stale = classify(survived, diffs, spec)
    score = killed_count / total if total else float("nan")
    print(f"   {killed_count}/{total} killed ({100 * score:.1f} %; {len(timeouts)} by a repeated timeout), {len(survived)} survived "
          f"({len(equivalent)} equivalent, {len(unexplained)} unexplained), {len(other)} other, {wall:.0f} s", flush=True)
    for name in unexplained + other:
        what = status.get(name, (previous or {}).get("other", {}).get(name, "other")) if name in other else "unexplained"
        if quiet:
            print(f"   [{what}] {name}: {change_of(diffs.get(name, '')) or '(no diff)'}", flush=True)
        else:
            print(f"   [{what}] {name}\n{diffs.get(name, '(no diff)')}", flush=True)
    for e in stale:
        print(f"   [stale equivalent] {e['function']}: {e['change']}", flush=True)
    rerun = {"survivors_of": {k: previous.get(k) for k in ("started", "commit", "dirty")}} if again is not None and previous else {}
    return {"module": module, "source": spec["source"], "source_sha256": sha, "tests": tests, "total": total,
            "killed": killed_count, "killed_names": killed, "timeouts": timeouts, **rerun,
            "survived": survived, "equivalent": equivalent, "unexplained": unexplained,
            "other": {n: status[n] for n in other}, "stale_equivalent": stale, "score": score,
            "wall_s": round(wall, 1), "started": started, "load_average": round(load, 2), "jobs": jobs,
            **measured, "diffs": diffs}


def save_entry(summary_path: Path, name: str, entry: dict) -> dict:
    """Write ``entry`` as module ``name``'s line of the summary and return the whole summary.

    Runs of other modules on the same tag may finish while this one runs: the file is re-read
    under an exclusive lock and only this module's entry replaced (writing back the summary read
    at the start lost the others' results), then written atomically through a private temporary
    file."""
    import fcntl

    with open(summary_path.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        summary = json.loads(summary_path.read_text(encoding="utf-8")) if summary_path.exists() else {}
        summary[name] = entry
        fd, tmp = tempfile.mkstemp(dir=summary_path.parent, prefix=".summary-", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(json.dumps(summary, indent=2, sort_keys=True, ensure_ascii=False) + "\n")
        os.replace(tmp, summary_path)
    return summary


def suggest(summary: dict, names: list[str]) -> str:
    """``[[modules.M.equivalent]]`` entries for the unexplained survivors of ``names``."""
    out = []
    for name in names:
        e = summary.get(name, {})
        for mutant in e.get("unexplained", []):
            change = change_of(e.get("diffs", {}).get(mutant, ""))
            out += [f"# {mutant}", f"[[modules.{name}.equivalent]]", f"function = {json.dumps(function_of(mutant))}",
                    f"change = {json.dumps(change, ensure_ascii=False)}", 'reason = ""', ""]
    return "\n".join(out)


def table(summary: dict, names: list[str]) -> str:
    """The scores of ``names`` as Markdown rows: killed / total, survivors, wall time."""
    rows = ["| module | source | killed / total | survivors (equivalent + unexplained) | wall |",
            "|---|---|---|---|---|"]
    for name in names:
        e = summary.get(name)
        if e is None:
            rows.append(f"| {name} | | not measured | | |")
        elif e.get("absent"):
            rows.append(f"| {name} | `{e['source']}` | did not exist | | |")
        elif "error" in e:
            rows.append(f"| {name} | | {e['error']} | | {e['wall_s']:.0f} s |")
        else:
            rows.append(f"| {name} | `{e['source']}` | {e['killed']}/{e['total']} = {100 * e['score']:.1f} % | "
                        f"{len(e['survived'])} ({len(e.get('equivalent', {}))} + {len(e.get('unexplained', e['survived']))}) "
                        f"| {e['wall_s']:.0f} s |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-m", "--module", action="append", default=[], help="only this module (repeatable)")
    parser.add_argument("--rev", help="measure the code and tests of this git revision instead of the work tree")
    parser.add_argument("-j", "--jobs", type=int, default=2, help="mutants tested at once (default 2)")
    parser.add_argument("--list", action="store_true", help="list the modules and their focused tests")
    parser.add_argument("--survivors", action="store_true", help="test only the last run's survivors again (same "
                                                                 "source only; its killed mutants stay killed)")
    parser.add_argument("--names", action="append", default=[], metavar="GLOB",
                        help="test only the last run's mutants whose names match GLOB again (repeatable; same source, "
                             "the others keep their result)")
    parser.add_argument("--quiet", action="store_true", help="unexplained survivors by name and mutated line, no diffs")
    parser.add_argument("--table", action="store_true", help="print the last scores (of --rev or the work tree) "
                                                             "as Markdown and stop")
    parser.add_argument("--suggest", action="store_true", help="print equivalent entries for the last run's "
                                                               "unexplained survivors and stop")
    args = parser.parse_args(argv)
    cfg = load_config()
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
    if args.rev is not None:
        revision(args.rev)            # an unknown revision is refused before anything is copied
    tag = args.rev or "worktree"
    base = ROOT / ".mutation" / tag.replace("/", "_")
    summary_path = base / "summary.json"
    summary = json.loads(summary_path.read_text(encoding="utf-8")) if summary_path.exists() else {}
    names = args.module or list(modules)
    if args.table or args.suggest:
        for name in names:   # against the equivalents listed now, not those of the run
            e = summary.get(name)
            if e and "survived" in e and name in modules:
                e["equivalent"], e["unexplained"], e["stale_equivalent"] = classify(
                    e["survived"], e.get("diffs", {}), modules[name])
        print(table(summary, names) if args.table else suggest(summary, names))
        return 0
    base.mkdir(parents=True, exist_ok=True)
    for name in names:
        previous = summary.get(name, {}) if args.survivors or args.names else None
        summary = save_entry(summary_path, name, run_module(name, modules[name], cfg, args.rev, base, args.jobs,
                                                            args.quiet, previous, args.names))
    print()
    print(table(summary, names))
    print(f"summary: {summary_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
