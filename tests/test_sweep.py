"""Sweeps: a small spec through a real local Dask cluster, resume, failures recorded, seeds, bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import ROOT
from workbench.controllers import CONTROLLERS
from workbench.errors import InputError
from workbench.sweep.engine import run_sweep
from workbench.sweep.plan import plan
from workbench.sweep.spec import read_spec

SMALL = f"""
scenario = "{ROOT / 'scenarios' / 'paper.toml'}"
controllers = ["kanayama", "samson"]
seed = 3
samples = 2
[set]
"scenario.simulation.duration" = 3.0
"scenario.disturbance.pose_noise" = [0.005, 0.005, 0.01]
[[axes]]
location = "controllers.kanayama.kx"
values = [1.0, 2.0]
[[axes]]
location = "start.distance"
random = "uniform"
low = 0.2
high = 1.0
"""


def _spec(tmp: Path, text: str = SMALL, name: str = "small.toml") -> Path:
    path = tmp / name
    path.write_text(text, encoding="utf-8")
    return path


def test_small_spec_runs_on_a_local_dask_cluster_of_two_workers(tmp_path):
    spec = _spec(tmp_path)
    s = run_sweep(spec, tmp_path / "out", workers=2, processes=False)
    runs = pd.read_csv(tmp_path / "out" / "runs.csv")
    # kanayama: 2 kx x 2 samples; samson does not depend on kx: 2 samples only
    assert (s.ok, s.failed, s.mode) == (6, 0, "local cluster (2 threads)")
    assert len(runs) == 6 and runs["run_id"].is_unique and (runs["status"] == "ok").all()
    steps = pd.read_csv(tmp_path / "out" / "steps.csv")
    assert len(steps) == 6 * 31 and set(steps["run_id"]) == set(runs["run_id"])
    assert runs["start.distance"].between(0.2, 1.0).all()
    assert runs.loc[runs.controller == "samson", "controllers.kanayama.kx"].isna().all()
    assert (runs["version_dask"] != "missing").all() and runs["dist_seed"].nunique() == 2


def test_same_spec_same_points_and_run_ids(tmp_path):
    a, b = (plan(read_spec(_spec(tmp_path))) for _ in range(2))
    assert [t.run_id for t in a.tasks] == [t.run_id for t in b.tasks]
    other = plan(read_spec(_spec(tmp_path, SMALL.replace("seed = 3", "seed = 4"), "other.toml")))
    assert {t.run_id for t in other.tasks}.isdisjoint(t.run_id for t in a.tasks)


def test_start_distance_places_the_robot_at_that_distance_from_the_reference_start(tmp_path):
    p = plan(read_spec(_spec(tmp_path)))
    for t in p.tasks:
        x, y, _ = t.scenario["initial"]["pose"]
        assert math.hypot(x - 1.1, y - 1.6) == pytest.approx(t.values["start.distance"])


def test_resume_after_an_interruption_runs_only_the_remaining_points(tmp_path):
    spec, out = _spec(tmp_path), tmp_path / "out"

    def stop(progress):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, workers=1, progress=stop)
    first = pd.read_csv(out / "runs.csv")
    assert 0 < len(first) < 6
    with open(out / "runs.csv", "a", encoding="utf-8") as fh:   # a row cut off mid-write
        fh.write("deadbeef,kanay")
    s = run_sweep(spec, out, workers=1)
    runs = pd.read_csv(out / "runs.csv")
    assert s.skipped == len(first) and s.ok == 6 - len(first)
    assert len(runs) == 6 and runs["run_id"].is_unique
    assert len(pd.read_csv(out / "steps.csv")) == 6 * 31


class _Flaky:
    name, diagnostic_names, diagnostics = "flaky", (), {}

    def __init__(self, fail: bool):
        self.params, self.fail = {"fail": fail}, fail

    def reset(self):
        pass

    def step(self, t, state, reference):
        if self.fail and t > 0.5:
            raise ZeroDivisionError("boom at t > 0.5")
        return 0.1, 0.0


def make_flaky(ctx):
    return _Flaky(bool(ctx.options.get("fail", False)))


def test_a_failing_point_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    monkeypatch.setitem(CONTROLLERS, "flaky", "tests.test_sweep:make_flaky")
    text = SMALL.replace('["kanayama", "samson"]', '["flaky"]').replace("kanayama.kx", "flaky.fail") \
        .replace("values = [1.0, 2.0]", "values = [false, true]")
    s = run_sweep(_spec(tmp_path, text), tmp_path / "out", workers=2, processes=False)
    runs = pd.read_csv(tmp_path / "out" / "runs.csv")
    assert (s.ok, s.failed) == (2, 2)
    bad = runs[runs.status == "failed"]
    assert (bad["controllers.flaky.fail"]).all() and bad["error"].str.contains("ZeroDivisionError: boom").all()
    assert runs.loc[runs.status == "ok", "total_error"].notna().all()
    again = run_sweep(_spec(tmp_path, text), tmp_path / "out", workers=1)
    assert (again.skipped, again.ok, again.failed) == (4, 0, 0)          # failed runs count as finished
    retried = run_sweep(_spec(tmp_path, text), tmp_path / "out", workers=1, retry_failed=True)
    assert (retried.skipped, retried.failed) == (2, 2)
    assert len(pd.read_csv(tmp_path / "out" / "runs.csv")) == 4


def test_other_specs_results_are_refused_unless_forced(tmp_path):
    out = tmp_path / "out"
    run_sweep(_spec(tmp_path), out, workers=1, limit=1)
    other = _spec(tmp_path, SMALL.replace("seed = 3", "seed = 9"), "other.toml")
    with pytest.raises(InputError, match="holds results of a different spec"):
        run_sweep(other, out, workers=1)
    s = run_sweep(other, out, workers=1, force=True)
    assert s.skipped == 0 and len(pd.read_csv(out / "runs.csv")) == 6


BAD = [
    ('location = "controllers.kanayama.kx"', 'location = "scenario.simulation.tss"',
     "axes[0].location: unknown location 'scenario.simulation.tss' (did you mean 'ts'?)"),
    ('location = "controllers.kanayama.kx"', 'location = "controllers.kanayam.kx"', "axes[0].location: unknown location"),
    ("values = [1.0, 2.0]", "values = []", "axes[0].values: empty axis"),
    ("low = 0.2\n", "", "axes[1].low: a random axis needs both bounds"),
    ("values = [1.0, 2.0]", 'values = [1.0, "fast"]', "axes[0].values[1]: kx: must be a number"),
    ("values = [1.0, 2.0]", "values = [1.0, -2.0]", "axes[0].values[1]: kx: must be > 0"),
    ('"scenario.simulation.duration" = 3.0', '"scenario.simulation.duration" = "long"',
     "set.\"scenario.simulation.duration\": simulation.duration: must be a number"),
]


@pytest.mark.parametrize("old,new,message", BAD, ids=[b[2][:30] for b in BAD])
def test_bad_specs_exit_2_with_a_located_line_and_write_nothing(tmp_path, cli, old, new, message):
    assert old in SMALL
    spec = _spec(tmp_path, SMALL.replace(old, new))
    r = cli("sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1")
    assert r.returncode == 2, r.stderr
    assert f"error: {spec}: {message}" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "out").exists()


def test_unreachable_scheduler_is_a_located_error_and_writes_nothing(tmp_path, cli):
    r = cli("sweep", str(_spec(tmp_path)), "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:9")
    assert r.returncode == 2
    assert "error: argument --scheduler: no Dask scheduler answers at 'tcp://127.0.0.1:9' within 5 s" in r.stderr
    assert not (tmp_path / "out").exists()


def test_cli_refuses_a_folder_of_another_spec_then_force_replaces(tmp_path, cli):
    out = tmp_path / "out"
    assert cli("sweep", str(_spec(tmp_path)), "--out", str(out), "--workers", "1", "--limit", "1", "--no-report").returncode == 0
    other = _spec(tmp_path, SMALL.replace("seed = 3", "seed = 9"), "other.toml")
    r = cli("sweep", str(other), "--out", str(out), "--workers", "1", "--no-report")
    assert r.returncode == 2 and f"error: argument --out: '{out}' holds results of a different spec" in r.stderr
    r = cli("sweep", str(other), "--out", str(out), "--workers", "1", "--no-report", "--force")
    assert r.returncode == 0 and "6 ok, 0 failed" in r.stdout


RULEBASE = f"""
scenario = "{ROOT / 'scenarios' / 'paper.toml'}"
controllers = ["fuzzy"]
[options.fuzzy]
rulebase = "{ROOT / 'rulebases' / 'paper.toml'}"
[[axes]]
location = "controllers.fuzzy.rulebase.inputs.range_error.scale"
values = [0.5, 2.0]
[[axes]]
location = "controllers.fuzzy.rulebase.inputs.range_error.terms.VBF.params[1]"
values = [0.2, 0.3]
"""


def test_rule_base_values_are_swept_by_location_as_new_files(tmp_path):
    p = plan(read_spec(_spec(tmp_path, RULEBASE)))
    texts = {t.files["rulebase"] for t in p.tasks}
    assert len(p.tasks) == 4 and len(texts) == 4
    assert all("VBF" in t for t in texts)


@pytest.mark.parametrize("old,new,message", [
    ("terms.VBF.params[1]", "terms.VBX.params[1]", "axes[1].location: unknown location 'rulebase.inputs.range_error.terms.VBX"),
    ("terms.VBF.params[1]", "terms.VBF.params[9]", "axes[1].location: unknown location: rulebase.inputs.range_error.terms.VBF.params has no item [9]"),
    ("values = [0.5, 2.0]", "values = [0.5, -2.0]", "axes[0].values[1]: scale: must be a number > 0"),
])
def test_bad_rule_base_locations_and_values_are_located(tmp_path, old, new, message):
    with pytest.raises(InputError) as info:
        plan(read_spec(_spec(tmp_path, RULEBASE.replace(old, new))))
    assert any(message in str(p) for p in info.value.problems), str(info.value)


def test_parquet_without_pyarrow_is_a_clear_error(tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name in ("pyarrow", "fastparquet") else real(name, *a))
    with pytest.raises(InputError, match="argument --format: Parquet needs pyarrow"):
        run_sweep(_spec(tmp_path), tmp_path / "out", workers=1, fmt="parquet")
    assert not (tmp_path / "out").exists()


def test_report_is_written_from_the_csvs(tmp_path):
    from workbench.sweep.report import write_report

    out = tmp_path / "out"
    run_sweep(_spec(tmp_path), out, workers=1)
    paths = write_report(out)
    assert {p.name for p in paths} == {"report.md", "small.png", "summary.csv"}
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "6 of 6 runs present (6 ok, 0 failed)" in text and "| samson |" in text


def test_cli_runs_on_two_local_worker_processes_with_a_progress_summary(tmp_path, cli):
    out = tmp_path / "out"
    r = cli("sweep", str(_spec(tmp_path)), "--out", str(out), "--workers", "2")
    assert r.returncode == 0, r.stderr
    assert "6 ok, 0 failed, 0 already done, 0 not run" in r.stdout and "local cluster (2 processes)" in r.stdout
    assert "ok 6  failed 0  remaining 0" in r.stderr           # the progress bar's last state
    assert (out / "report.md").exists() and len(pd.read_csv(out / "runs.csv")) == 6


def test_parquet_results_hold_the_same_runs_and_resume_by_run_id(tmp_path):
    """--format parquet: the same runs as CSV, readable with pandas, and a rerun finds them done."""
    pytest.importorskip("pyarrow")
    spec = _spec(tmp_path)
    csv = run_sweep(spec, tmp_path / "csv", workers=1)
    pq = run_sweep(spec, tmp_path / "pq", workers=1, fmt="parquet")
    assert pq.ok == csv.ok == 6
    runs = pd.concat([pd.read_parquet(p) for p in sorted((tmp_path / "pq" / "runs").glob("*.parquet"))])
    ref = pd.read_csv(tmp_path / "csv" / "runs.csv")
    assert sorted(runs["run_id"]) == sorted(ref["run_id"])
    merged = runs.set_index("run_id")["total_error"].sort_index()
    assert merged.to_numpy() == pytest.approx(ref.set_index("run_id")["total_error"].sort_index().to_numpy(), rel=1e-9)
    again = run_sweep(spec, tmp_path / "pq", workers=1, fmt="parquet")
    assert again.ok == 0 and again.skipped == 6
