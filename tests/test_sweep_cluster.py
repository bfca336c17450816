"""A real Dask cluster: a scheduler and worker processes started with Dask's own ``dask scheduler``
and ``dask worker`` commands (``python -m distributed.cli.dask_*``, the same entry points), never
an in-process LocalCluster. The independent truth is the same sweep run in this process: the
cluster must give the same run ids and the same metrics to CSV precision; a worker killed with
SIGKILL mid-sweep must lose no run; a worker with another workbench version is refused."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from tests.test_sweep import SMALL

ROOT = Path(__file__).resolve().parents[1]

#: Columns that measure the machine (times) rather than the run; every other column must match.
TIMING = ("wall_time_s", "compute_time_median_s", "compute_time_p95_s", "compute_time_max_s", "compute_time_total_s",
          "deadline_misses")

# 96 runs: batched sweeps cut 24 runs into two chunks of 12 (workbench.sweep.chunks), one per
# worker, so the kill came after both had finished about one run in ten; 96 are six chunks.
LONGER = f"""
scenario = "{ROOT / 'scenarios' / 'paper.toml'}"
controllers = ["kanayama"]
seed = 11
samples = 96
steps = "every 10"
[set]
"scenario.simulation.duration" = 6.0
"scenario.disturbance.pose_noise" = [0.005, 0.005, 0.01]
[[axes]]
location = "start.distance"
random = "uniform"
low = 0.2
high = 1.0
"""


def _env() -> dict[str, str]:
    path = os.environ.get("PYTHONPATH", "")
    return dict(os.environ, PYTHONPATH=f"{ROOT}{os.pathsep}{path}" if path else str(ROOT), PYTHONWARNINGS="ignore")


class Cluster:
    """``dask scheduler`` and ``dask worker`` processes on localhost, stopped by :meth:`stop`."""

    def __init__(self, tmp: Path, workers: int, preload: Path | None = None):
        self.tmp, self.file = tmp, tmp / "scheduler.json"
        self.procs: list[subprocess.Popen[bytes]] = []
        self.workers: list[subprocess.Popen[bytes]] = []
        self._start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(self.file)], "scheduler")
        self.address = self.await_address()
        for i in range(workers):
            self.add_worker(f"w{i}", preload)
        self.wait_for(workers)

    def await_address(self) -> str:
        """The scheduler's address, once it has written its scheduler file."""
        deadline = time.monotonic() + 120
        while not self.file.exists() or not self.file.read_text():
            assert time.monotonic() < deadline, "the scheduler did not start: " + self.log("scheduler")
            time.sleep(0.2)
        time.sleep(0.2)
        return str(json.loads(self.file.read_text())["address"])

    def _start(self, args: list[str], name: str) -> subprocess.Popen[bytes]:
        log = open(self.tmp / f"{name}.log", "wb")
        proc = subprocess.Popen([sys.executable, "-m", *args], stdout=log, stderr=subprocess.STDOUT, env=_env(), cwd=self.tmp)
        log.close()
        self.procs.append(proc)
        return proc

    def log(self, name: str) -> str:
        path = self.tmp / f"{name}.log"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""

    def add_worker(self, name: str, preload: Path | None = None) -> subprocess.Popen[bytes]:
        args = ["distributed.cli.dask_worker", "--scheduler-file", str(self.file), "--nthreads", "1", "--no-nanny",
                "--no-dashboard", "--name", name, "--host", "127.0.0.1"]
        if preload is not None:
            args += ["--preload", str(preload)]
        proc = self._start(args, name)
        self.workers.append(proc)
        return proc

    def wait_for(self, n: int) -> None:
        from distributed import Client

        deadline = time.monotonic() + 180
        with Client(self.address, timeout=30) as client:
            while len(client.scheduler_info()["workers"]) < n:
                assert time.monotonic() < deadline, "workers did not join: " + self.log("w0")
                time.sleep(0.3)

    def stop(self) -> None:
        for proc in reversed(self.procs):
            if proc.poll() is None:
                proc.terminate()
        for proc in self.procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("cluster"), 2)
    yield c
    c.stop()


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True, text=True, cwd=cwd,
                          env=_env(), timeout=600)


def _comparable(path: Path) -> pd.DataFrame:
    runs = pd.read_csv(path, dtype={"run_id": str}).set_index("run_id").sort_index()
    return runs.drop(columns=[c for c in runs.columns if c in TIMING])


def _local(tmp: Path, text: str) -> pd.DataFrame:
    spec = tmp / "local.toml"
    spec.write_text(text, encoding="utf-8")
    r = _cli("sweep", str(spec), "--out", str(tmp / "local"), "--workers", "1", "--no-report", "--format", "csv")
    assert r.returncode == 0, r.stderr
    return _comparable(tmp / "local" / "runs.csv")


def test_a_sweep_through_dask_scheduler_and_workers_equals_the_local_run(tmp_path, cluster):
    spec = tmp_path / "small.toml"
    spec.write_text(SMALL, encoding="utf-8")
    r = _cli("sweep", str(spec), "--out", str(tmp_path / "remote"), "--scheduler", cluster.address, "--no-report",
             "--format", "csv")
    assert r.returncode == 0, r.stderr
    assert f"on scheduler {cluster.address}" in r.stdout
    remote = _comparable(tmp_path / "remote" / "runs.csv")
    local = _local(tmp_path, SMALL)
    assert list(remote.index) == list(local.index) and len(remote) == 6
    assert (remote["status"] == "ok").all()
    # same metrics to CSV precision (10 significant digits: the files are written with %.10g)
    pd.testing.assert_frame_equal(remote, local, check_exact=False, rtol=1e-9, atol=0)
    # the steps came back too, through the scheduler, one complete block per run
    steps = pd.read_csv(tmp_path / "remote" / "steps.csv", dtype={"run_id": str})
    assert steps.groupby("run_id")["step"].count().tolist() == [31] * 6


def test_a_client_of_ones_own_is_used_and_left_open(tmp_path, cluster):
    """``run_sweep(scheduler=Client(...))``: how a TLS cluster (a Client made with a Security) is
    used from Python; the sweep runs on it and the caller's client stays open."""
    from distributed import Client

    from workbench.errors import InputError
    from workbench.sweep.engine import run_sweep

    spec = tmp_path / "small.toml"
    spec.write_text(SMALL, encoding="utf-8")
    with Client(cluster.address, timeout=30) as client:
        s = run_sweep(spec, tmp_path / "out", scheduler=client, fmt="csv")
        assert (s.ok, s.failed, s.mode) == (6, 0, f"scheduler {cluster.address}")
        assert client.status == "running" and len(client.scheduler_info()["workers"]) == 2
    with pytest.raises(InputError, match="argument scheduler: must be an address"):
        run_sweep(spec, tmp_path / "other", scheduler=object())
    assert not (tmp_path / "other").exists()


def test_grade_through_the_same_cluster_equals_grade_in_process(tmp_path, cluster):
    args = ["grade", "tests/data/grade", "exercises/range_lag/teacher/solution.toml", "exercises/range_lag/starter.toml"]
    remote = _cli(*args, "--out", str(tmp_path / "remote"), "--scheduler", cluster.address)
    assert remote.returncode == 0, remote.stderr
    local = _cli(*args, "--out", str(tmp_path / "local"), "--workers", "1")
    assert local.returncode == 0, local.stderr
    assert remote.stdout.splitlines()[0].split()[:4] == ["100", "/", "100", "solution.toml"]
    a = pd.read_csv(tmp_path / "remote" / "summary.csv")
    b = pd.read_csv(tmp_path / "local" / "summary.csv")
    keep = [c for c in a.columns if "time" not in c]
    pd.testing.assert_frame_equal(a[keep], b[keep])


def test_a_worker_killed_mid_sweep_loses_no_run(tmp_path):
    """SIGKILL one of two workers once the first results are in: the scheduler hands its chunk to
    the other worker, every run finishes once, and the result equals the local run."""
    (tmp_path / "c").mkdir()
    c = Cluster(tmp_path / "c", 2)
    try:
        spec = tmp_path / "longer.toml"
        spec.write_text(LONGER, encoding="utf-8")
        out = tmp_path / "remote"
        sweep = subprocess.Popen([sys.executable, "-m", "workbench", "sweep", str(spec), "--out", str(out), "--scheduler",
                                  c.address, "--no-report", "--format", "csv"], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True, cwd=ROOT, env=_env())
        deadline = time.monotonic() + 300
        rows = 0
        while rows < 1:
            assert sweep.poll() is None, sweep.communicate()
            assert time.monotonic() < deadline, "no result arrived"
            time.sleep(0.05)
            runs = out / "runs.csv"
            rows = len(runs.read_text().splitlines()) - 1 if runs.exists() else 0
        victim = c.workers[0]
        victim.send_signal(signal.SIGKILL)
        victim.wait()
        at_kill = len((out / "runs.csv").read_text().splitlines()) - 1
        stdout, stderr = sweep.communicate(timeout=600)
        assert sweep.returncode == 0, stderr
        assert at_kill < 96, "the sweep had finished before the kill; the test proves nothing"
        assert "96 ok, 0 failed" in stdout, stdout
        remote = _comparable(out / "runs.csv")
        assert remote.index.is_unique and (remote["status"] == "ok").all()
        local = _local(tmp_path, LONGER)
        assert list(remote.index) == list(local.index)
        pd.testing.assert_frame_equal(remote, local, check_exact=False, rtol=1e-9, atol=0)
        # and the sweep itself killed (SIGKILL) mid-way resumes: nothing lost, nothing twice
        again = tmp_path / "again"
        sweep = subprocess.Popen([sys.executable, "-m", "workbench", "sweep", str(spec), "--out", str(again), "--scheduler",
                                  c.address, "--no-report", "--format", "csv"], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True, cwd=ROOT, env=_env())
        while not (again / "runs.csv").exists() or len((again / "runs.csv").read_text().splitlines()) < 2:
            assert sweep.poll() is None, sweep.communicate()
            assert time.monotonic() < deadline + 300, "no result arrived"
            time.sleep(0.05)
        sweep.send_signal(signal.SIGKILL)
        sweep.wait()
        r = _cli("sweep", str(spec), "--out", str(again), "--scheduler", c.address, "--no-report", "--format", "csv")
        assert r.returncode == 0, r.stderr
        resumed = _comparable(again / "runs.csv")
        assert list(resumed.index) == list(local.index)
        pd.testing.assert_frame_equal(resumed, local, check_exact=False, rtol=1e-9, atol=0)
        steps = pd.read_csv(again / "steps.csv", dtype={"run_id": str})
        assert not steps.duplicated(["run_id", "step"]).any()
        assert steps.groupby("run_id")["step"].apply(list).tolist() == [list(range(0, 61, 10))] * 96
    finally:
        c.stop()


def test_a_worker_with_another_workbench_version_is_refused(tmp_path):
    """A worker whose workbench reports another version (set by a --preload script, as an older
    install would): the sweep is refused with one line naming that worker, and writes nothing."""
    preload = tmp_path / "older.py"
    preload.write_text("import workbench._version as v\nv.__version__ = '0.0.1-older'\n", encoding="utf-8")
    (tmp_path / "c").mkdir()
    c = Cluster(tmp_path / "c", 1, preload)
    try:
        spec = tmp_path / "small.toml"
        spec.write_text(SMALL, encoding="utf-8")
        r = _cli("sweep", str(spec), "--out", str(tmp_path / "out"), "--scheduler", c.address, "--no-report")
        assert r.returncode == 2, (r.stdout, r.stderr)
        assert "Traceback" not in r.stderr
        errors = [line for line in r.stderr.splitlines() if line.startswith("error: ")]
        assert len(errors) == 1 and "argument --scheduler" in errors[0], r.stderr
        assert "has workbench 0.0.1-older" in errors[0] and "install the same version" in errors[0]
        assert not (tmp_path / "out" / "runs.csv").exists()
    finally:
        c.stop()


def test_a_chunk_refuses_to_run_on_another_version():
    from workbench.sweep.worker import VersionMismatch, run_chunk, worker_version

    with pytest.raises(VersionMismatch, match=f"has workbench {worker_version()}, the sweep was started with 9.9"):
        run_chunk([], 0, version="9.9")
    assert run_chunk([], 0, version=worker_version()) == []
