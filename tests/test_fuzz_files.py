"""Fuzz: scenario, rule-base and sweep files — mutated from the shipped files and generated from
scratch — through `workbench check`, `run` and `sweep`, as a user would run them.

Every example must end in exit 0, or in exit 2 with one located line per problem
(``error: SOURCE: [LOCATION: ]MESSAGE``) and no traceback; nothing may be written outside the
output folder (the command runs in an empty folder, hostile names point at a canary folder,
the inputs must stay as they were, the repository stays clean); and each command must finish
within a subprocess timeout (a hang fails the example; nothing times the command itself).

Settings profile: ``WB_FUZZ_EXAMPLES`` examples per test (default 5: about a minute of CI time
on two workers, each example being one to three subprocesses), ``deadline=None`` (the time is bounded
by the subprocess timeouts, not by hypothesis), derandomised in CI so a failure reproduces; set
``WB_FUZZ_EXAMPLES=200 WB_FUZZ_RANDOM=1`` for a long randomised local run.
"""

from __future__ import annotations

import copy
import math
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, event, given, settings, strategies as st

from tests.conftest import ROOT

EXAMPLES = int(os.environ.get("WB_FUZZ_EXAMPLES", "5"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=not os.environ.get("WB_FUZZ_RANDOM"),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
                database=None)
#: Subprocess timeouts [s]: generous for a loaded 2-core machine; a hang exceeds them by far.
TIMEOUT = {"check": 90, "run": 120, "sweep": 180}
#: Accepted scenarios longer than this are checked but not run (run time is not what is fuzzed).
MAX_RUN_STEPS = 2000

SCENARIOS = [ROOT / "scenarios" / "paper.toml", ROOT / "scenarios" / "figure8.toml",
             ROOT / "exercises" / "range_lag" / "teacher" / "hidden_noisy.toml"]
RULEBASES = sorted((ROOT / "rulebases").glob("*.toml"))
SWEEPS = sorted((ROOT / "sweeps").glob("*.toml"))
CANARY = "CANARY"

LINE = re.compile(r"^(error: )?(?P<source>[^:\n]+?): (?P<rest>.+)$")


def _load(path: Path) -> dict[str, Any]:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def _small_sweep(path: Path) -> dict[str, Any]:
    """A shipped sweep made cheap: absolute scenario, 1 s runs, at most two values per axis, and
    the MPC replaced by the Kanayama law (building an MPC costs seconds of imports per command)."""
    data = _load(path)
    data["scenario"] = str((path.parent / data["scenario"]).resolve())
    data["controllers"] = list(dict.fromkeys("kanayama" if c.startswith("mpc") else c for c in data["controllers"]))
    data["axes"] = [a for a in data.get("axes", []) if not a["location"].startswith("controllers.mpc")]
    data.get("options", {}).pop("mpc", None)
    data.setdefault("set", {})["scenario.simulation.duration"] = 1.0
    data["samples"] = 1
    for axis in data.get("axes", []):
        if "values" in axis:
            axis["values"] = axis["values"][:2]
        if "linspace" in axis:
            axis["linspace"][2] = 2
    data.pop("report", None)
    return data


def _hostile_strings(canary: Path) -> st.SearchStrategy[str]:
    return st.sampled_from(["", "a\x00b", "\x1b[31m", "../../escaped", f"{canary}/absolute", "/", "..", "CON",
                            "x" * 150, "☃ snow", "a/b", "Fuzzy", "trailing.", "\ufeffbom"]) | st.text(max_size=12)


HOSTILE_NUMBERS = st.sampled_from([0, -1, 1, 2**63 - 1, -2**63, 0.0, -0.0, 1e-300, -1e-300, 1e308, -1e308,
                                   math.inf, -math.inf, math.nan, 1e12, 0.5, 3.0]) | st.floats() | st.integers()


def _values(canary: Path) -> st.SearchStrategy[Any]:
    scalar = HOSTILE_NUMBERS | _hostile_strings(canary) | st.booleans()
    return st.recursive(scalar, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
        st.sampled_from(["name", "ts", "x", "kind", "values", "pose", "radius"]) | st.text(max_size=6), inner, max_size=3),
        max_leaves=6)


def _paths(data: Any, here: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [here]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, here + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, here + (i,))
    return out


def _like(old: Any, canary: Path) -> st.SearchStrategy[Any]:
    """Mostly a value of the same type as ``old`` (so that some edits are accepted and the run
    goes on), sometimes anything."""
    anything = _values(canary)
    if isinstance(old, bool):
        same: st.SearchStrategy[Any] = st.booleans()
    elif isinstance(old, int):
        same = st.integers(-3, 10**6) | st.sampled_from([0, 1, 2**63 - 1, -2**63])
    elif isinstance(old, float):
        scaled = [old * f for f in (0.0, 0.5, 2.0, -1.0, 10.0, 1e-3)] + [old + 1e-9]
        same = st.sampled_from(scaled) | HOSTILE_NUMBERS
    elif isinstance(old, str):
        same = st.just(old) | _hostile_strings(canary)
    elif isinstance(old, list):
        same = st.tuples(*[_like(v, canary) for v in old]).map(list) if old else st.just([])
    else:
        same = st.just(old)
    return st.one_of(same, same, anything)


@st.composite
def mutated(draw: Any, base: dict[str, Any], canary: Path) -> dict[str, Any]:
    """``base`` with 0–3 edits: a value replaced (mostly by one of its type), a key deleted, an
    unknown key added."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(0, 3))):
        paths = _paths(data)
        path = draw(st.sampled_from(paths))
        op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add"]))
        parent: Any = data
        for part in path[:-1]:
            parent = parent[part]
        if not path:
            op = "add"
        if op == "add":
            target = parent[path[-1]] if path and isinstance(parent[path[-1]], dict) else data
            target[draw(st.sampled_from(["foo", "kind", "name", "tss"]) | st.text(max_size=8))] = draw(_values(canary))
        elif op == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(_like(parent[path[-1]], canary))
    return data


@st.composite
def file_bytes(draw: Any, base: Path | dict[str, Any], canary: Path) -> bytes:
    """The bytes of a file: a mutated shipped file, mutated TOML text, or one from scratch."""
    how = draw(st.sampled_from(["data", "data", "data", "text", "scratch"]))
    if how == "scratch":
        data = draw(st.dictionaries(st.sampled_from(["trajectory", "inputs", "rules", "scenario", "axes", "report",
                                                     "kind", "simulation"]) | st.text(max_size=6),
                                    _values(canary), max_size=4))
    else:
        data = draw(mutated(base if isinstance(base, dict) else _load(base), canary))
    try:
        raw = tomli_w.dumps(data).encode("utf-8", "surrogatepass")
    except (TypeError, ValueError):
        raw = b"x = 1\n"
    if how == "text":
        cut = draw(st.integers(0, len(raw)))
        raw = draw(st.sampled_from([raw[:cut], raw[:cut] + draw(st.binary(max_size=6)) + raw[cut:], b"\xef\xbb\xbf" + raw,
                                    raw + raw[:cut]]))
    return raw


def _snapshot(folder: Path, skip: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*")
            if p.is_file() and skip not in p.parents}


def _workbench(args: list[str], cwd: Path, timeout: int) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONWARNINGS="error::RuntimeWarning")
    try:
        return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True, text=True,
                              cwd=cwd, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"workbench {' '.join(args)} did not finish within {timeout} s")


def _assert_clean(res: subprocess.CompletedProcess[str], inputs: list[Path]) -> None:
    event(f"{res.args[3]} exit {res.returncode}")       # --hypothesis-show-statistics shows how many ran
    assert "Traceback" not in res.stderr and "RuntimeWarning" not in res.stderr, res.stderr[-3000:]
    assert res.returncode in (0, 2), (res.returncode, res.stderr[-3000:])
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]
    if res.returncode == 2:
        assert errors, res.stderr[-3000:]
    for line in errors:
        m = LINE.match(line)
        assert m and m.group("rest").strip() and len(line) < 4000, line[:500]
    if res.returncode == 0:
        for path in inputs:
            assert path.exists()


@pytest.fixture(scope="module")
def repository_stays_clean():
    def status() -> str:
        return subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, capture_output=True,
                              text=True).stdout

    before = status()
    yield
    assert status() == before


def _case(tmp_path_factory: Any) -> tuple[Path, Path, Path]:
    case = tmp_path_factory.mktemp("fuzz")
    (case / "in").mkdir()
    (case / "cwd").mkdir()
    (case / CANARY).mkdir()
    return case, case / "in", case / "cwd"


def _finish(case: Path, inputs_before: dict[str, tuple[int, int]], out: Path) -> None:
    assert _snapshot(case / "in", out) == inputs_before, "an input changed"
    assert not list((case / CANARY).iterdir()), "something was written through a hostile absolute name"
    assert not [p for p in (case / "cwd").rglob("*")], "something was written into the working folder"
    assert not [p for p in case.rglob("escaped*") if out not in p.parents], "a ../ name escaped the output folder"


@FUZZ
@given(data=st.data())
def test_check_of_mutated_and_generated_files(tmp_path_factory, repository_stays_clean, data):
    case, inp, cwd = _case(tmp_path_factory)
    canary = case / CANARY
    files = []
    for i, base in enumerate([data.draw(st.sampled_from(SCENARIOS)), data.draw(st.sampled_from(RULEBASES)),
                              _small_sweep(data.draw(st.sampled_from(SWEEPS)))]):
        folder = inp / ("scenarios", "rulebases", "sweeps")[i]
        folder.mkdir(exist_ok=True)
        path = folder / f"f{i}.toml"
        path.write_bytes(data.draw(file_bytes(base, canary)))
        files.append(path)
    before = _snapshot(inp, cwd)
    res = _workbench(["check", *map(str, files)], cwd, TIMEOUT["check"])
    _assert_clean(res, files)
    ok = {ln.split(" ", 1)[1].split(" (")[0] for ln in res.stdout.splitlines() if ln.startswith("ok: ")}
    for path in files:                       # every file is either ok or has its own located errors
        assert (str(path) in ok) != any(str(path) in ln for ln in res.stderr.splitlines() if ln.startswith("error: ")), \
            (path, res.stdout, res.stderr[-2000:])
    _finish(case, before, cwd / "none")


def _steps(raw: bytes) -> float:
    try:
        sim = tomllib.loads(raw.decode("utf-8")).get("simulation", {})
        return float(sim.get("duration", 30.0)) / float(sim.get("ts", 0.1))
    except (ValueError, TypeError, AttributeError, ZeroDivisionError, tomllib.TOMLDecodeError):
        return 0.0


@FUZZ
@given(data=st.data())
def test_run_of_mutated_scenarios_and_rule_bases(tmp_path_factory, repository_stays_clean, data):
    case, inp, cwd = _case(tmp_path_factory)
    canary = case / CANARY
    base = _load(data.draw(st.sampled_from(SCENARIOS)))
    base["simulation"] = dict(base.get("simulation", {}), duration=2.0)
    scenario, rulebase = inp / "s.toml", inp / "rb.toml"
    raw = data.draw(file_bytes(base, canary))
    scenario.write_bytes(raw)
    rulebase.write_bytes(data.draw(file_bytes(data.draw(st.sampled_from(RULEBASES)), canary)))
    if _steps(raw) > MAX_RUN_STEPS:
        raw = raw + b"\n"                    # a long run: `check` it only (its run time is not fuzzed)
        res = _workbench(["check", str(scenario)], cwd, TIMEOUT["check"])
        _assert_clean(res, [scenario])
        return
    before = _snapshot(inp, cwd)
    out = cwd / "out"
    res = _workbench(["run", str(scenario), "-c", "kanayama", "-c", "fuzzy", "--rulebase", str(rulebase), "--out", str(out)],
                     cwd, TIMEOUT["run"])
    _assert_clean(res, [scenario, rulebase])
    if res.returncode == 0:
        assert {p.name for p in out.iterdir()} == {"steps.csv", "runs.csv", "manifest.json"}
    else:
        assert not out.exists()
    out_files = [p for p in cwd.rglob("*") if out not in p.parents and p != out]
    assert not out_files, out_files
    if out.exists():
        import shutil

        shutil.rmtree(out)
    _finish(case, before, out)


@FUZZ
@given(data=st.data())
def test_sweep_of_mutated_specs(tmp_path_factory, repository_stays_clean, data):
    case, inp, cwd = _case(tmp_path_factory)
    canary = case / CANARY
    spec = inp / "w.toml"
    spec.write_bytes(data.draw(file_bytes(_small_sweep(data.draw(st.sampled_from(SWEEPS))), canary)))
    before = _snapshot(inp, cwd)
    out = cwd / "out"
    res = _workbench(["sweep", str(spec), "--out", str(out), "--workers", "1", "--limit", "2", "--no-report"],
                     cwd, TIMEOUT["sweep"])
    _assert_clean(res, [spec])
    assert not [p for p in cwd.iterdir() if p != out]
    if out.exists():
        import shutil

        shutil.rmtree(out)
    _finish(case, before, out)
