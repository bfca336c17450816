"""Sweep resume after a kill between writing a run's steps and its runs.csv row: the resumed
folder holds every run once in runs.csv and exactly one complete block of steps per run."""

from __future__ import annotations

import os

import pandas as pd
import pytest

from tests.test_sweep import SMALL
from workbench.sweep.engine import run_sweep

N_STEPS = 31        # SMALL runs 3 s at Ts = 0.1 s: t = 0, 0.1, …, 3.0 (6 runs: kanayama 2 kx × 2 starts, samson 2)


def _spec(tmp_path):
    path = tmp_path / "resume.toml"
    path.write_text(SMALL, encoding="utf-8")
    return path


def assert_one_block_per_run(out):
    """runs.csv: each run once; steps.csv: per run exactly one contiguous block of steps 0 … 30."""
    runs = pd.read_csv(out / "runs.csv", dtype={"run_id": str})
    steps = pd.read_csv(out / "steps.csv", dtype={"run_id": str})
    assert runs["run_id"].is_unique and len(runs) == 6
    assert set(steps["run_id"]) == set(runs["run_id"])
    blocks = (steps["run_id"] != steps["run_id"].shift()).cumsum()
    per_block = steps.groupby(blocks)["run_id"].first()
    assert per_block.is_unique, "a run's steps are split into more than one block"
    for run_id, block in steps.groupby("run_id"):
        assert block["step"].tolist() == list(range(N_STEPS)), run_id
    return runs, steps


def test_resume_after_steps_were_written_but_not_their_runs_rows(tmp_path):
    """Cut the last two runs.csv rows (and leave half a steps line) as a kill right after the steps
    append would: the resume reruns exactly those two runs and their steps appear once."""
    spec, out = _spec(tmp_path), tmp_path / "out"
    first = run_sweep(spec, out, workers=1)
    assert first.ok == 6
    complete, _ = assert_one_block_per_run(out)
    lines = (out / "runs.csv").read_text(encoding="utf-8").splitlines(keepends=True)
    (out / "runs.csv").write_text("".join(lines[:-2]), encoding="utf-8")      # rows of the last 2 runs lost
    with open(out / "steps.csv", "a", encoding="utf-8") as fh:
        fh.write(f"{complete['run_id'].iloc[-1]},kanayama,paper,0,0.0,1.1")   # and a half-written line
    again = run_sweep(spec, out, workers=1)
    assert (again.skipped, again.ok) == (4, 2)
    runs, _ = assert_one_block_per_run(out)
    assert set(runs["run_id"]) == set(complete["run_id"])


def test_a_real_interruption_inside_the_append(tmp_path, monkeypatch):
    """Interrupt the sweep at the first fsync, which follows the steps append of the first finished
    batch and precedes its runs.csv rows; then resume without the interruption."""
    spec, out = _spec(tmp_path), tmp_path / "out"
    real = os.fsync
    seen: list[int] = []

    def killed(fd):
        real(fd)
        if os.path.basename(os.readlink(f"/proc/self/fd/{fd}")) == "steps.csv":   # not the folder lock's fsync
            seen.append(fd)
            if len(seen) == 1:
                raise KeyboardInterrupt("killed between the steps and the runs.csv row")

    monkeypatch.setattr(os, "fsync", killed)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, workers=1)
    monkeypatch.setattr(os, "fsync", real)
    steps = pd.read_csv(out / "steps.csv", dtype={"run_id": str})
    runs = pd.read_csv(out / "runs.csv", dtype={"run_id": str})
    orphans = set(steps["run_id"]) - set(runs["run_id"])
    assert orphans, "the interruption did not leave steps without their runs.csv row"
    again = run_sweep(spec, out, workers=1)
    assert again.ok + again.skipped == 6 and again.ok >= len(orphans)
    assert_one_block_per_run(out)


def test_sweep_json_records_what_made_the_folder(tmp_path):
    """sweep.json names the spec (path, SHA-256), its plan (key, tasks, controllers, axes, samples,
    seed), the format, the command and the runs.csv columns, which are runs.csv's header."""
    import hashlib
    import json

    spec, out = _spec(tmp_path), tmp_path / "out"
    run_sweep(spec, out, workers=1, limit=1, command="workbench sweep small.toml")
    m = json.loads((out / "sweep.json").read_text(encoding="utf-8"))
    assert m["spec"] == str(spec) and m["spec_sha256"] == hashlib.sha256(spec.read_bytes()).hexdigest()
    # --limit 1 stops before every task was made, so tasks is the plan's upper bound: 2 kx × 2 samples
    # × 2 controllers = 8 (samson ignores kx: a full run makes 6 distinct runs and records 6)
    assert (m["format"], m["tasks"], m["seed"], m["samples"], m["command"]) == (
        "csv", 8, 3, 2, "workbench sweep small.toml")
    assert m["controllers"] == ["kanayama", "samson"] and len(m["spec_key"]) >= 16
    assert [a["location"] for a in m["axes"]] == ["controllers.kanayama.kx", "start.distance"]
    assert [a["random"] for a in m["axes"]][1] == "uniform"
    header = (out / "runs.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    assert m["columns"] == header and header[:5] == ["run_id", "controller", "scenario", "status", "error"]
    assert {"numpy", "dask"} <= set(m["versions"]) and "python_implementation" in m["platform"]
