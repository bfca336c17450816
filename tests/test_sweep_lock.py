"""Issue 10 item 7: one writer per output folder (real concurrent processes), stale locks taken
over, and resume repairing duplicated, malformed, orphan and incomplete rows."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import ROOT
from workbench.errors import InputError
from workbench.folders import LOCK_NAME, FolderLock, describe_holder
from workbench.sweep.engine import run_sweep

SPEC = f"""
scenario = "{ROOT / 'scenarios' / 'paper.toml'}"
controllers = ["kanayama", "samson"]
seed = 5
samples = {{samples}}
[set]
"scenario.simulation.duration" = {{duration}}
[report]
kind = "box"
[[axes]]
location = "start.distance"
random = "uniform"
low = 0.2
high = 1.0
"""


def _spec(tmp: Path, samples: int = 3, duration: float = 2.0) -> Path:
    path = tmp / "lock.toml"
    path.write_text(SPEC.format(samples=samples, duration=duration), encoding="utf-8")
    return path


def _start(spec: Path, out: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "workbench", "sweep", str(spec), "--out", str(out), "--workers", "1",
                             "--no-report"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env=dict(os.environ, PYTHONWARNINGS="ignore"))


def _wait_for_rows(out: Path, proc: subprocess.Popen[str], timeout: float = 300) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        runs = out / "runs.csv"
        if runs.exists() and runs.read_text(encoding="utf-8").count("\n") >= 2:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the first sweep ended early: {proc.communicate()}")
        time.sleep(0.2)
    raise AssertionError("the first sweep wrote no row in time")


def test_a_second_sweep_into_the_same_folder_is_refused_naming_the_holder(tmp_path, cli):
    """The attack: two sweeps into one --out made 600 rows for 300 run ids. Now the second is
    refused (exit 2, nothing written) with the first one's pid, host and start time."""
    spec, out = _spec(tmp_path, samples=400), tmp_path / "out"
    first = _start(spec, out)
    try:
        _wait_for_rows(out, first)
        before = (out / "runs.csv").read_bytes()
        second = cli("sweep", str(spec), "--out", str(out), "--workers", "1", "--no-report")
        assert second.returncode == 2, second.stderr
        line, = second.stderr.strip().splitlines()
        assert line.startswith(f"error: argument --out: '{out}' is being written by another workbench process: "
                               f"pid {first.pid} on host {socket.gethostname()} since ")
        assert "workbench sweep" in line and "Traceback" not in second.stderr
        assert (out / "runs.csv").read_bytes()[:len(before)] == before   # the second wrote nothing
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    # the lock of the killed process is stale: the next run takes it over, says so and resumes
    r = cli("sweep", str(_spec(tmp_path, samples=400)), "--out", str(out), "--workers", "1", "--no-report", "--limit", "3")
    assert r.returncode == 0, r.stderr
    assert f"note: took over the lock of '{out}' left by pid {first.pid}" in r.stderr and "no longer running" in r.stderr
    runs = pd.read_csv(out / "runs.csv")
    assert runs["run_id"].is_unique and not (out / LOCK_NAME).exists()


def test_the_lock_is_exclusive_between_processes_and_released_after_a_failure(tmp_path):
    folder = tmp_path / "out"
    code = ("import sys, time\nfrom workbench.folders import FolderLock\n"
            "with FolderLock(sys.argv[1], 'holder'):\n    print('locked', flush=True)\n    time.sleep(60)\n")
    holder = subprocess.Popen([sys.executable, "-c", code, str(folder)], stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
        with pytest.raises(InputError, match=f"pid {holder.pid} on host .* \\(holder\\)"):
            FolderLock(folder).acquire()
    finally:
        holder.kill()
        holder.wait()
    lock = FolderLock(folder, "me")
    assert "no longer running" in lock.acquire()
    info = json.loads((folder / LOCK_NAME).read_text())
    assert info["pid"] == os.getpid() and describe_holder(info).endswith("(me)")
    lock.release()
    assert not (folder / LOCK_NAME).exists()
    with pytest.raises(ZeroDivisionError):
        with FolderLock(folder):
            raise ZeroDivisionError
    assert not (folder / LOCK_NAME).exists() and folder.is_dir()


def test_a_refused_sweep_leaves_no_lock_file_behind(tmp_path):
    out = tmp_path / "new"
    spec = _spec(tmp_path)
    (tmp_path / "other.toml").write_text(spec.read_text().replace("seed = 5", "seed = 6"))
    run_sweep(spec, out, workers=1, limit=1)
    with pytest.raises(InputError, match="holds results of a different spec"):
        run_sweep(tmp_path / "other.toml", out, workers=1)
    assert not (out / LOCK_NAME).exists()


def _corrupt_like_two_writers(out: Path) -> None:
    """What two concurrent writers left: every row twice, an orphan step block, a torn line in
    the middle, and one run whose step block lost a line."""
    runs = (out / "runs.csv").read_text(encoding="utf-8").splitlines(keepends=True)
    steps = (out / "steps.csv").read_text(encoding="utf-8").splitlines(keepends=True)
    orphan = [ln.replace(ln.split(",", 1)[0], "00000000deadbeef", 1) for ln in steps[1:32]]
    torn = steps[40][: len(steps[40]) // 2] + steps[41][len(steps[41]) // 2:]
    lost_run = steps[70].split(",", 1)[0]
    body = [ln for ln in steps[1:] if ln is not steps[70]]
    (out / "runs.csv").write_text("".join(runs + runs[1:]), encoding="utf-8")
    (out / "steps.csv").write_text("".join(steps[:1] + body + orphan + [torn] + body), encoding="utf-8")
    (out / "lost_run").write_text(lost_run)


def test_resume_repairs_duplicates_orphans_torn_and_incomplete_rows(tmp_path):
    spec, out = _spec(tmp_path), tmp_path / "out"
    first = run_sweep(spec, out, workers=1)
    assert first.ok == 6
    clean_runs = pd.read_csv(out / "runs.csv").set_index("run_id").sort_index()
    clean_steps = pd.read_csv(out / "steps.csv")
    _corrupt_like_two_writers(out)
    lost = (out / "lost_run").read_text()
    (out / "lost_run").unlink()
    again = run_sweep(spec, out, workers=1)
    assert (again.skipped, again.ok) == (5, 1)        # only the run whose steps were incomplete runs again
    notes = "\n".join(again.notes)
    assert f"repaired {out / 'runs.csv'}: removed 6 duplicate rows" in notes
    assert "duplicate step rows" in notes and "step rows of runs without a runs.csv row" in notes
    assert "incomplete step blocks (those runs run again)" in notes
    runs = pd.read_csv(out / "runs.csv").set_index("run_id").sort_index()
    steps = pd.read_csv(out / "steps.csv")
    assert runs.index.is_unique and list(runs.index) == list(clean_runs.index)
    assert not steps.duplicated(["run_id", "step"]).any() and len(steps) == len(clean_steps)
    assert lost in set(steps["run_id"]) and "00000000deadbeef" not in set(steps["run_id"])
    assert runs["total_error"].to_numpy() == pytest.approx(clean_runs["total_error"].to_numpy(), rel=1e-9)
    from workbench.sweep.report import write_report

    write_report(out)
    summary = pd.read_csv(out / "summary.csv")
    assert summary["runs"].sum() == 6                    # each run counted once


def test_a_forked_worker_does_not_keep_a_killed_holders_lock(tmp_path):
    """Local Dask workers are forked while the sweep holds its lock; they drop their copy at once,
    so killing the sweep (kill -9) frees the folder even while its workers live on."""
    folder, ready = tmp_path / "out", tmp_path / "ready"
    # the child says it is ready in a file of its own (on the shared stdout its line and the
    # parent's could run together under load)
    code = ("import os, sys, time\nfrom pathlib import Path\nfrom workbench.folders import FolderLock\n"
            "lock = FolderLock(sys.argv[1], 'parent')\nlock.acquire()\n"
            "child = os.fork()\n"
            "if child == 0:\n    Path(sys.argv[2]).write_text('ready')\n    time.sleep(60)\n    os._exit(0)\n"
            "print(child, flush=True)\ntime.sleep(60)\n")
    parent = subprocess.Popen([sys.executable, "-c", code, str(folder), str(ready)], stdout=subprocess.PIPE, text=True,
                              cwd=ROOT)
    assert parent.stdout is not None
    child = int(parent.stdout.readline().strip())
    deadline = time.monotonic() + 60
    while not (ready.exists() and ready.read_text() == "ready"):   # the child's fork hook has run
        assert time.monotonic() < deadline, "the forked child never became ready"
        time.sleep(0.05)
    try:
        with pytest.raises(InputError, match=f"pid {parent.pid} "):
            FolderLock(folder).acquire()
        parent.kill()
        parent.wait()
        lock = FolderLock(folder)
        assert "no longer running" in lock.acquire()       # the child still runs, and holds nothing
        lock.release()
    finally:
        os.kill(child, signal.SIGKILL)
