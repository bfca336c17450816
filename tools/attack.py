"""The hostile-user attack of issue 10, re-runnable: every command, as a subprocess, classified.

    python tools/attack.py                  # all cases, 2 at a time, the table at the end
    python tools/attack.py --only eval      # the cases whose id or group contains "eval"
    python tools/attack.py --jobs 1 --json attack.json --keep

Each case runs ``python -m workbench ...`` in a folder of its own (``cases/<id>/`` under a work
folder: its inputs in ``in/``, its allowed outputs, a private ``HOME`` and ``TMPDIR``) with a
timeout, and is classified by what it did:

- ``ok``: exit 0; ``refused``: exit 2 with every ``error:`` line located (``error: SOURCE: ...``,
  or click's ``Error: ... 'ARG'``) and no traceback; ``traceback``: a Python traceback anywhere
  in the output; ``hang``: still running after the case's timeout (60 s unless the case says
  otherwise; the whole process group is killed); ``unclean``: any other exit, an unlocated error
  line, or a Python warning printed to the user;
- ``outside``: anything created, changed or removed outside the folders the case may write (its
  ``--out``, or the file it names as output): the case folder, its inputs, the shared data copy,
  the canary folder hostile names point at, its ``HOME``, and the repository (checked at the end);
- ``lost``: an earlier output changed by a command that failed, or any output file that is not
  complete (CSV that does not parse, JSON, PNG without its end chunk, HTML/SVG without its
  closing tag, TOML/.fis that does not parse), temporary files left by a command that ended
  normally, or a case's own consistency check (duplicate run ids, rows missing ...).

Cases are in ``tools/attack_cases.py`` (data files in ``tests/attack/``). Expected outcomes
(``expect``) are checked too: an input that should be refused but is accepted is listed as
``unexpected``. Not part of the test suite (it takes minutes); its regression tests are
``tests/test_attack_*.py``. See ``docs/limits.md`` ("Attack re-run") for the last table.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
import tomllib
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

REPO = Path(__file__).resolve().parents[1]
DATA_DIRS = ("scenarios", "rulebases", "reports", "sweeps", "exercises", "settings")
CLASSES = ("ok", "refused", "traceback", "hang", "unclean")
LOCATED = re.compile(r"^error: \S.*?: \S")
CLICK_ERROR = re.compile(r"^Error: .*('|\")")
PY_WARNING = re.compile(r"(^|\s)\S+\.py:\d+: \w*Warning:|^\w*Warning: ")


@dataclass
class Case:
    """One attack: ``argv`` after ``workbench`` (tokens @DATA@, @CASE@, @CANARY@, @IN@ replaced)."""

    id: str
    group: str
    argv: list[str] = field(default_factory=list)
    files: dict[str, str | bytes] = field(default_factory=dict)     # in/NAME -> content (tokens replaced in str)
    setup: Callable[["Ctx"], None] | None = None                      # FIFOs, links, earlier outputs ...
    allowed: tuple[str, ...] = ("out",)                              # writable paths, relative to the case folder
    expect: str = "any"                                              # "refuse", "ok" or "any"
    timeout: float = 60.0
    verify: Callable[["Ctx", "Outcome"], list[str]] | None = None    # extra data checks
    runner: Callable[["Ctx"], "Outcome"] | None = None                # kill and concurrency trials
    own_cache: bool = False                                          # a private table cache folder
    ok_codes: tuple[int, ...] = (0,)


@dataclass
class Outcome:
    rc: int | None
    out: str
    err: str
    seconds: float
    hung: bool = False
    notes: list[str] = field(default_factory=list)


@dataclass
class Ctx:
    root: Path
    case: Case
    dir: Path

    @property
    def data(self) -> Path:
        return self.root / "data"

    @property
    def canary(self) -> Path:
        return self.root / "canary"

    @property
    def inp(self) -> Path:
        return self.dir / "in"

    def sub(self, text: str) -> str:
        return (text.replace("@DATA@", str(self.data)).replace("@CANARY@", str(self.canary))
                .replace("@CASE@", str(self.dir)).replace("@IN@", str(self.inp)))

    def env(self) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if not k.startswith(("WORKBENCH_", "DASK_", "PYTEST"))}
        env.update(PYTHONPATH=str(REPO), HOME=str(self.dir / "home"), TMPDIR=str(self.dir / "tmp"),
                   MPLBACKEND="Agg", MPLCONFIGDIR=str(self.root / "mpl"), PYTHONUNBUFFERED="1",
                   XDG_CACHE_HOME=str(self.dir / "cache" if self.case.own_cache else self.root / "cache"),
                   COLUMNS="200", TERM="dumb")
        env.pop("PYTHONWARNINGS", None)
        return env

    def start(self, argv: list[str], **kw: Any) -> subprocess.Popen[str]:
        return subprocess.Popen([sys.executable, "-m", "workbench", *[self.sub(a) for a in argv]], cwd=self.dir,
                                env=self.env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                errors="replace", start_new_session=True, **kw)

    def run(self, argv: list[str], timeout: float | None = None) -> Outcome:
        return finish(self.start(argv), self.case.timeout if timeout is None else timeout)


def finish(proc: subprocess.Popen[str], timeout: float, t0: float | None = None) -> Outcome:
    """Wait for ``proc`` (its whole process group is killed after ``timeout`` s)."""
    t0 = time.monotonic() if t0 is None else t0
    try:
        out, err = proc.communicate(timeout=max(0.1, timeout - (time.monotonic() - t0)))
        hung = False
    except subprocess.TimeoutExpired:
        kill_group(proc)
        out, err = proc.communicate()
        hung = True
    kill_group(proc)   # leftovers (local Dask workers of a killed main process)
    return Outcome(proc.returncode, out, err, time.monotonic() - t0, hung)


def kill_group(proc: subprocess.Popen[str]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


# ---------------------------------------------------------------- snapshots and file checks

def snapshot(top: Path, skip: Callable[[Path], bool] = lambda p: False) -> dict[str, tuple[Any, ...]]:
    """path -> (kind, size, digest) of everything under ``top`` (links not followed)."""
    found: dict[str, tuple[Any, ...]] = {}
    if not top.exists() and not top.is_symlink():
        return found
    stack = [top]
    while stack:
        p = stack.pop()
        if skip(p):
            continue
        try:
            st = p.lstat()
        except OSError:
            continue
        rel = str(p.relative_to(top))
        if stat.S_ISDIR(st.st_mode):
            found[rel] = ("dir", stat.S_IMODE(st.st_mode))
            try:
                stack.extend(sorted(p.iterdir()))
            except OSError:
                pass
        elif stat.S_ISREG(st.st_mode):
            found[rel] = ("file", st.st_size, _digest(p, st), stat.S_IMODE(st.st_mode))
        elif stat.S_ISLNK(st.st_mode):
            found[rel] = ("link", os.readlink(p))
        else:
            found[rel] = ("special", stat.S_IFMT(st.st_mode))
    return found


def _digest(p: Path, st: os.stat_result) -> str:
    if st.st_size > 64 * 1024 * 1024:
        return f"mtime:{st.st_mtime_ns}"
    h = hashlib.sha256()
    try:
        with open(p, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    except OSError as exc:
        return f"unreadable:{exc.errno}"
    return h.hexdigest()


def changes(before: dict[str, Any], after: dict[str, Any]) -> list[str]:
    out = [f"new {k}" for k in after if k not in before]
    out += [f"removed {k}" for k in before if k not in after]
    out += [f"changed {k}" for k in before if k in after and before[k] != after[k]]
    return sorted(out)


TEMP = re.compile(r"(\.tmp$|\.tmp-|^\.[^/]*\.old-\d+$|^\.[^/]+\.[a-z0-9_]{8}$)")


def incomplete(path: Path) -> str | None:
    """Why the output file ``path`` is not a complete file of its kind (None if it is)."""
    name = path.name
    if TEMP.search(name) and not name.startswith(".workbench"):
        return "temporary file left"
    try:
        raw = path.read_bytes()
    except OSError as exc:
        return f"unreadable ({exc.strerror})"
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            import pandas as pd

            if raw.strip():
                pd.read_csv(path)
        elif suffix == ".json":
            json.loads(raw.decode("utf-8"))
        elif suffix == ".png" and not raw.endswith(b"IEND\xaeB`\x82"):
            return "PNG without its end chunk"
        elif suffix in (".html", ".svg") and raw.rstrip()[-7:].lower() not in (b"</html>", b"></svg>", b"</svg>"[-7:]):
            if not raw.rstrip().lower().endswith((b"</html>", b"</svg>")):
                return f"{suffix} without its closing tag"
        elif suffix == ".toml":
            tomllib.loads(raw.decode("utf-8-sig"))
        elif suffix == ".fis":
            text = raw.decode("utf-8-sig")
            if "[System]" not in text or "[Rules]" not in text:
                return ".fis without [System] or [Rules]"
        elif suffix in (".npz", ".zip", ".parquet") and suffix != ".parquet":
            with zipfile.ZipFile(path) as z:
                if z.testzip() is not None:
                    return "damaged zip"
    except Exception as exc:  # noqa: BLE001 - any parse failure means a damaged file
        return f"does not parse ({type(exc).__name__}: {str(exc)[:80]})"
    return None


def damaged(folder: Path) -> list[str]:
    """Every output file under ``folder`` that is not complete, with its reason."""
    found = []
    if folder.is_file():
        why = incomplete(folder)
        return [f"{folder.name}: {why}"] if why else []
    for p in sorted(folder.rglob("*")) if folder.is_dir() else []:
        if p.is_symlink():
            continue
        if p.is_dir():
            if TEMP.search(p.name):
                found.append(f"{p.relative_to(folder)}: temporary folder left")
            continue
        if p.is_file():
            why = incomplete(p)
            if why:
                found.append(f"{p.relative_to(folder)}: {why}")
    return found


# ---------------------------------------------------------------- classification

def classify(case: Case, res: Outcome) -> str:
    text = res.out + res.err
    if res.hung:
        return "hang"
    if "Traceback (most recent call last)" in text:
        return "traceback"
    if res.rc in case.ok_codes and res.rc != 2:
        return "ok" if not _warnings(res) else "unclean"
    if res.rc == 2:
        errors = [ln for ln in res.err.splitlines() if ln.startswith(("error:", "Error:"))]
        if errors and all(LOCATED.match(ln) or CLICK_ERROR.match(ln) for ln in errors) and not _warnings(res):
            return "refused"
        res.notes.append("unlocated: " + (errors[0] if errors else res.err.strip()[-200:] or "(no message)"))
        return "unclean"
    res.notes.append(f"exit {res.rc}: {res.err.strip()[-300:]}")
    return "unclean"


def _warnings(res: Outcome) -> bool:
    bad = [ln for ln in res.err.splitlines() if PY_WARNING.search(ln)]
    if bad:
        res.notes.append("python warning: " + bad[0][:200])
    return bool(bad)


def run_case(root: Path, case: Case, keep: bool) -> dict[str, Any]:
    d = root / "cases" / case.id
    shutil.rmtree(d, ignore_errors=True)
    for sub in ("in", "home", "tmp"):
        (d / sub).mkdir(parents=True)
    ctx = Ctx(root, case, d)
    for name, content in case.files.items():
        p = ctx.inp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, str):
            p.write_text(ctx.sub(content), encoding="utf-8")
        else:
            p.write_bytes(content)
    if case.setup is not None:
        case.setup(ctx)
    allowed = [d / a for a in case.allowed]

    def skip(p: Path) -> bool:
        return any(p == a for a in allowed) or p == d / "tmp" or p == d / "cache"

    before_case, before_out = snapshot(d, skip), {a: snapshot(a) for a in allowed}
    before_bad = {a: set(damaged(a)) for a in allowed}   # damage a case planted itself is not the command's
    before_data, before_canary = snapshot(ctx.data), snapshot(ctx.canary)
    res = case.runner(ctx) if case.runner is not None else ctx.run(case.argv)
    kind = classify(case, res)
    outside = changes(before_case, snapshot(d, skip)) + [f"data: {c}" for c in changes(before_data, snapshot(ctx.data))]
    outside += [f"canary: {c}" for c in changes(before_canary, snapshot(ctx.canary))]
    lost: list[str] = []
    for a in allowed:
        if res.rc != 0 and not res.hung and case.runner is None:
            lost += [f"{a.name}: {c} by a command that failed" for c in changes(before_out[a], snapshot(a))
                     if not c.startswith("new ") and ".workbench" not in c]
        if not res.hung and case.runner is None:
            lost += [f"{a.name}/{x}" for x in damaged(a) if x not in before_bad[a]]
    if case.runner is not None and not res.hung:
        lost += [n for n in res.notes if n.startswith("LOST")]
        lost += [f"{a.name}/{x} after the re-run" for a in allowed for x in damaged(a)]
    if case.verify is not None:
        lost += case.verify(ctx, res)
    temp_left = sorted(str(p.relative_to(d / "tmp")) for p in (d / "tmp").iterdir()) if (d / "tmp").is_dir() else []
    unexpected = ""
    if case.expect == "refuse" and kind == "ok":
        unexpected = "accepted an input that should be refused"
    elif case.expect == "ok" and kind == "refused":
        unexpected = "refused an input that should be accepted: " + res.err.strip().splitlines()[-1][:200]
    if not keep and not (outside or lost or kind in ("traceback", "hang", "unclean") or unexpected):
        shutil.rmtree(d, ignore_errors=True)
    return {"id": case.id, "group": case.group, "class": kind, "rc": res.rc, "seconds": round(res.seconds, 2),
            "outside": outside, "lost": lost, "unexpected": unexpected, "temp_left": temp_left,
            "notes": res.notes, "stderr": res.err[-3000:], "stdout": res.out[-1000:],
            "argv": [ctx.sub(a) for a in case.argv]}


# ---------------------------------------------------------------- the whole run

def prepare(root: Path) -> None:
    (root / "cases").mkdir(parents=True, exist_ok=True)
    for sub in ("canary", "cache", "mpl"):
        (root / sub).mkdir(exist_ok=True)
    (root / "cache").chmod(0o700)
    if not (root / "data").exists():
        for name in DATA_DIRS:
            shutil.copytree(REPO / name, root / "data" / name)


def repo_state() -> list[str]:
    out = subprocess.run(["git", "status", "--porcelain", "--ignored", "-uall"], cwd=REPO, capture_output=True,
                         text=True).stdout.splitlines()
    noise = ("__pycache__", ".mypy_cache", ".pytest_cache", ".hypothesis", ".egg-info", "mutants", ".ruff_cache")
    return sorted(ln for ln in out if not any(n in ln for n in noise))


def table(results: list[dict[str, Any]]) -> str:
    groups = sorted({r["group"] for r in results})
    head = ("group", "tried", "ok", "refused", "traceback", "hang", "unclean", "outside", "lost", "unexpected")
    rows = []
    for g in groups + ["all"]:
        rs = [r for r in results if g in ("all", r["group"])]
        rows.append((g, len(rs), *[sum(r["class"] == c for r in rs) for c in CLASSES],
                     sum(bool(r["outside"]) for r in rs), sum(bool(r["lost"]) for r in rs),
                     sum(bool(r["unexpected"]) for r in rs)))
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append", default=[], help="run cases whose id or group contains this")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--work", type=Path, default=None, help="work folder (default: a new temporary one)")
    parser.add_argument("--json", type=Path, default=None, help="write every case's result here")
    parser.add_argument("--keep", action="store_true", help="keep every case folder (default: only the bad ones)")
    parser.add_argument("--seed", type=int, default=10, help="seed of the kill moments")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(REPO / "tools"))
    import attack_cases

    root = args.work or Path(tempfile.mkdtemp(prefix="wb-attack-"))
    prepare(root)
    cases = attack_cases.all_cases(args.seed)
    ids = [c.id for c in cases]
    dupes = {i for i in ids if ids.count(i) > 1}
    if dupes:
        raise SystemExit(f"duplicate case ids: {sorted(dupes)}")
    if args.only:
        cases = [c for c in cases if any(o in c.id or o == c.group for o in args.only)]
    repo_before = repo_state()
    t0 = time.monotonic()
    lock = threading.Lock()
    results: list[dict[str, Any]] = []

    def one(case: Case) -> dict[str, Any]:
        try:
            r = run_case(root, case, args.keep)
        except Exception as exc:  # noqa: BLE001 - a harness fault is reported, not hidden
            r = {"id": case.id, "group": case.group, "class": "unclean", "rc": None, "seconds": 0, "outside": [],
                 "lost": [], "unexpected": "", "temp_left": [], "notes": [f"HARNESS: {type(exc).__name__}: {exc}"],
                 "stderr": "", "stdout": "", "argv": case.argv}
        bad = r["class"] not in ("ok", "refused") or r["outside"] or r["lost"] or r["unexpected"]
        with lock:
            results.append(r)
            mark = "!!" if bad else "  "
            print(f"{mark} {len(results):3d}/{len(cases)} {r['class']:9s} {r['seconds']:6.1f}s {case.id}", flush=True)
        return r

    # long cases first, so that the pool's tail is short
    order = sorted(cases, key=lambda c: -c.timeout)
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        list(pool.map(one, order))
    repo_after = repo_state()
    if repo_after != repo_before:
        results.append({"id": "repository", "group": "global", "class": "ok", "rc": 0, "seconds": 0,
                        "outside": sorted(set(repo_after) - set(repo_before)), "lost": [], "unexpected": "",
                        "temp_left": [], "notes": [], "stderr": "", "stdout": "", "argv": []})
    results.sort(key=lambda r: r["id"])
    print()
    for r in results:
        if r["class"] not in ("ok", "refused") or r["outside"] or r["lost"] or r["unexpected"]:
            print(f"--- {r['id']} [{r['class']}, exit {r['rc']}, {r['seconds']} s] {' '.join(r['argv'])[:300]}")
            for key in ("outside", "lost"):
                for item in r[key][:8]:
                    print(f"    {key}: {item}")
            if r["unexpected"]:
                print(f"    unexpected: {r['unexpected']}")
            for n in r["notes"][:4]:
                print(f"    note: {n[:400]}")
            if r["class"] in ("traceback", "unclean"):
                print("    " + "\n    ".join(r["stderr"].strip().splitlines()[-6:]))
    print()
    print(table([r for r in results if r["group"] != "global"]))
    litter = [r for r in results if r["temp_left"]]
    print(f"\nwall {time.monotonic() - t0:.0f} s; repository changes: {len(set(repo_after) - set(repo_before))}; "
          f"cases leaving files in their TMPDIR: {len(litter)}; work folder {root}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    if args.work is None and not args.keep and not any(r["class"] in ("traceback", "hang", "unclean") or r["outside"]
                                                       or r["lost"] for r in results):
        shutil.rmtree(root, ignore_errors=True)
    bad = any(r["class"] in ("traceback", "hang") or r["outside"] or r["lost"] for r in results)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
