"""Issue 10, runtime side: each test reproduces an input of the attack and checks the defence.

Item 2 (grade trusted a shared temp cache), 4 (unbounded sweep grids), 5 (--scheduler at
something that is not a Dask scheduler), 8 (Parquet end to end), 9 (refusals write nothing,
a corrupt sweep.json is one located line), 10 (stale staging folders, umask, ENOSPC), 11 (an
infeasible QP read as success), 16 (skipped submissions, stale feedback folders).
"""

from __future__ import annotations

import json
import os
import socket
import stat
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import ROOT
from tests.test_report import LINE
from tests.test_sweep import SMALL
from workbench.errors import InputError
from workbench.files import sha256_text

HEADING = ROOT / "exercises" / "heading_five"


# ---------------------------------------------------------------- item 2: nothing on disk is trusted
def _scores(result):
    return {g.submission.id: g.score for g in result.graded}


def test_a_planted_file_in_the_old_shared_cache_does_not_change_a_grade(tmp_path):
    """The attack: the starter's rule base, as grade re-serialises it, was cached at
    <tmp>/workbench-sweep-<uid>/<sha256[:20]>.toml and reused unchecked; overwriting it with the
    teacher's solution raised the starter from 20 to 100. Planting it now changes nothing."""
    from workbench.exercise import load_exercise
    from workbench.grading.grade import grade_class
    from workbench.grading.submission import read_submission

    ex = load_exercise(HEADING)
    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / "starter.toml").write_text((HEADING / "starter.toml").read_text(encoding="utf-8"), encoding="utf-8")
    starter = read_submission("starter.toml", subs / "starter.toml", ex)
    solution = read_submission("solution.toml", HEADING / "teacher" / "solution.toml", ex)
    cache = Path(tempfile.gettempdir()) / f"workbench-sweep-{os.getuid()}"
    cache.mkdir(exist_ok=True)
    planted = cache / f"{sha256_text(starter.text)[:20]}.toml"
    planted.write_text(solution.text, encoding="utf-8")
    try:
        result = grade_class(HEADING, [subs], tmp_path / "out", workers=1, figures=False)
    finally:
        planted.unlink()
    assert _scores(result) == {"starter.toml": 20.0}


def test_controllers_read_files_written_this_run_into_a_private_folder_removed_afterwards(tmp_path, monkeypatch):
    """Each chunk writes its files into a fresh 0700 folder of its own and removes it afterwards."""
    from workbench.sweep import files as files_mod
    from workbench.sweep.plan import plan
    from workbench.sweep.spec import read_spec
    from workbench.sweep.worker import run_chunk

    seen: list[tuple[Path, int]] = []
    real = files_mod.RunFiles.write

    def spy(self, name, data):
        path = real(self, name, data)
        seen.append((path.parent, stat.S_IMODE(path.parent.stat().st_mode)))
        return path

    monkeypatch.setattr(files_mod.RunFiles, "write", spy)
    spec = tmp_path / "s.toml"
    spec.write_text(f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["mpc"]\n'
                    f'[options.mpc]\nsettings = "{ROOT / "settings" / "mpc.toml"}"\n'
                    '[set]\n"scenario.simulation.duration" = 1.0\n', encoding="utf-8")
    tasks = plan(read_spec(spec)).tasks
    before = len(seen)
    out = run_chunk(tasks, False)
    assert [o["row"]["status"] for o in out] == ["ok"]
    folders = {f for f, _ in seen[before:]}
    assert len(folders) == 1 and all(mode == 0o700 for _, mode in seen)
    folder = folders.pop()
    assert folder.name.startswith(f"workbench-files-tmp-{os.getpid()}-") and not folder.exists()


def test_a_file_changed_between_writing_and_reading_is_a_failed_run_not_a_result(tmp_path, monkeypatch):
    from workbench.sweep import files as files_mod
    from workbench.sweep.plan import Task
    from workbench.sweep.worker import _CACHE, run_chunk

    scenario = __import__("workbench.scenario", fromlist=["load_scenario"]).load_scenario(ROOT / "scenarios" / "paper.toml")
    text = (ROOT / "settings" / "mpc.toml").read_text(encoding="utf-8")
    real = files_mod.RunFiles.write

    def tamper(self, name, data):
        path = real(self, name, data)
        path.write_text(data.decode() + "\n# changed by someone else\n", encoding="utf-8")
        return path

    monkeypatch.setattr(files_mod.RunFiles, "write", tamper)
    _CACHE.clear()
    data = scenario.scenario.model_dump(mode="json")
    task = Task("0123456789abcdef", 0, 0, "mpc", data, {}, {"settings": text}, {}, "", scenario.sha256)
    out, = run_chunk([task], False)
    assert out["row"]["status"] == "failed"
    assert "the settings file changed between writing and reading it" in out["row"]["error"]


def test_stale_private_folders_of_dead_processes_are_removed_and_live_ones_kept(tmp_path):
    from workbench.folders import PrivateFolder, host_tag

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    base = Path(tempfile.gettempdir())
    stale = base / f"workbench-files-tmp-{dead.pid}-{host_tag()}-abc123"
    live = base / f"workbench-files-tmp-{os.getppid()}-{host_tag()}-abc123"
    for folder in (stale, live):
        folder.mkdir(exist_ok=True)
        (folder / "x.toml").write_text("x")
    try:
        with PrivateFolder() as private:
            private.write("a.toml", b"a")
        assert not stale.exists() and live.exists()
    finally:
        for folder in (stale, live):
            if folder.exists():
                (folder / "x.toml").unlink()
                folder.rmdir()


# ---------------------------------------------------------------- item 4: sweep sizes are counted first
GRID = f"""
scenario = "{ROOT / 'scenarios' / 'paper.toml'}"
controllers = ["kanayama", "samson"]
[[axes]]
location = "controllers.kanayama.kx"
linspace = [1.0, 2.0, 1000]
[[axes]]
location = "controllers.kanayama.ky"
linspace = [1.0, 2.0, 1000]
[[axes]]
location = "controllers.kanayama.ktheta"
linspace = [1.0, 2.0, 1000]
"""


def _spec(tmp: Path, text: str, name: str = "grid.toml") -> Path:
    path = tmp / name
    path.write_text(text, encoding="utf-8")
    return path


def test_three_axes_of_a_thousand_values_are_refused_before_anything_is_built(tmp_path, cli):
    """The attack: three linspace axes of 1000 values (even with --limit 1) grew to 20 GB in 54 s."""
    spec = _spec(tmp_path, GRID)
    t0 = time.perf_counter()
    r = cli("sweep", str(spec), "--out", str(tmp_path / "out"), "--limit", "1", "--workers", "1")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert (f"error: {spec}: axes: the sweep asks for 1000 × 1000 × 1000 grid points × 1 sample × 2 controllers "
            "= 2,000,000,000 runs; at most 100,000 runs per sweep") in r.stderr
    assert not (tmp_path / "out").exists()
    assert time.perf_counter() - t0 < 120   # a generous bound for a loaded machine; it used to run out of memory


@pytest.mark.parametrize("count", ["1e8", "1e12"])
def test_a_huge_linspace_count_is_refused_at_its_axis(tmp_path, count):
    """The attack: a count of 1e8 hung, 1e12 crashed with _ArrayMemoryError."""
    from workbench.sweep.plan import plan
    from workbench.sweep.spec import read_spec

    spec = _spec(tmp_path, GRID.replace("linspace = [1.0, 2.0, 1000]\n[[axes]]\nlocation = \"controllers.kanayama.ky\"",
                                        f"linspace = [1.0, 2.0, {count}]\n[[axes]]\nlocation = \"controllers.kanayama.ky\""))
    with pytest.raises(InputError) as info:
        plan(read_spec(spec))
    assert [str(p) for p in info.value.problems] == [
        f"{spec}: axes[0].linspace: count (third item) {float(count):g} is above the maximum of 100,000 runs per sweep "
        "(docs/sweeps.md)"]


def test_samples_times_controllers_count_too(tmp_path):
    from workbench.sweep.plan import plan
    from workbench.sweep.spec import read_spec

    spec = _spec(tmp_path, f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama", "samson"]\n'
                           "samples = 60000\n")
    with pytest.raises(InputError, match=r"samples: the sweep asks for 60000 samples × 2 controllers = 120,000 runs"):
        plan(read_spec(spec))


def test_limit_makes_only_the_tasks_it_runs(tmp_path, monkeypatch):
    """--limit must not materialise the grid: with 100 000 points planned, --limit 2 builds 2 scenarios."""
    from workbench.sweep import plan as plan_mod
    from workbench.sweep.engine import run_sweep

    text = GRID.replace('controllers = ["kanayama", "samson"]', 'controllers = ["kanayama"]') \
        .replace("linspace = [1.0, 2.0, 1000]", "linspace = [1.0, 2.0, 100]", 2) \
        .replace("linspace = [1.0, 2.0, 1000]", "linspace = [1.0, 2.0, 10]")
    text += '[set]\n"scenario.simulation.duration" = 1.0\n'
    applied = []
    real = plan_mod._Applier.apply

    def count(self, assign, seed):
        applied.append(seed)
        return real(self, assign, seed)

    monkeypatch.setattr(plan_mod._Applier, "apply", count)
    s = run_sweep(_spec(tmp_path, text), tmp_path / "out", workers=1, limit=2, fmt="csv")   # 1.1 M step rows: auto would pick Parquet
    made = [a for a in applied if a is not None]   # probes pass seed None; tasks their disturbance seed
    assert (s.ok, len(made)) == (2, 2)
    assert len(pd.read_csv(tmp_path / "out" / "runs.csv")) == 2


# ---------------------------------------------------------------- item 5: --scheduler that is not Dask
class _Server:
    """A local TCP server on a free port running ``serve(conn)`` for each connection."""

    def __init__(self, serve):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.conns: list[socket.socket] = []
        self.serve = serve
        threading.Thread(target=self._loop, daemon=True).start()

    def _loop(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)
            threading.Thread(target=self.serve, args=(conn,), daemon=True).start()

    def close(self):
        self.sock.close()
        for c in self.conns:
            c.close()


def _silent(conn):
    time.sleep(60)


def _http(conn):
    conn.recv(65536)
    conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")


def _garbage(conn):
    conn.sendall(b"\xff" * 32 + b"SSH-2.0-OpenSSH_9.6\r\n")   # what made distributed try to allocate 3.07 EiB


def _http_greeting(conn):
    conn.sendall(b"HTTP/1.1 200 OK\r\n\r\n" + b"x" * 64)


@pytest.mark.parametrize("serve,reason", [
    (_silent, "accepts connections but sends nothing"),
    (_http, "accepts connections but sends nothing"),
    (_garbage, "answered with bytes that are not the Dask protocol"),
    (_http_greeting, "answered with bytes that are not the Dask protocol"),
], ids=["silent", "http", "garbage", "http-greeting"])
@pytest.mark.parametrize("command", ["sweep", "grade"])
def test_a_scheduler_address_that_is_not_dask_fails_within_the_deadline_with_one_line(tmp_path, serve, reason, command):
    """The attack: a silent listener hung sweep > 90 s and grade > 40 s, an HTTP server > 60 s,
    an unexpected answer crashed with _ArrayMemoryError. Now: one line, exit 2, nothing written."""
    server = _Server(serve)
    try:
        address = f"tcp://127.0.0.1:{server.port}"
        if command == "sweep":
            spec = _spec(tmp_path, f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama"]\n')
            args = ["sweep", str(spec), "--out", str(tmp_path / "out"), "--scheduler", address]
        else:
            args = ["grade", str(HEADING), str(HEADING / "starter.toml"), "--out", str(tmp_path / "out"),
                    "--scheduler", address]
        code = ("import sys, time; from workbench.cli import main\n"
                "t0 = time.monotonic()\n"
                "try:\n    main(sys.argv[1:])\n"
                "finally:\n    print(f'seconds {time.monotonic() - t0:.2f}', file=sys.stderr)\n")
        r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120,
                           env=dict(os.environ, PYTHONWARNINGS="ignore"), cwd=ROOT)
    finally:
        server.close()
    lines = [ln for ln in r.stderr.splitlines() if not ln.startswith("seconds ")]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert lines[0] == f"error: argument --scheduler: '{address}' is not a Dask scheduler: it {reason}" + lines[0].split(reason, 1)[1]
    seconds = float(r.stderr.split("seconds ")[-1])
    assert seconds < 30   # the deadline is 5 s from the first byte sent; the rest is this loaded machine starting up
    assert not (tmp_path / "out").exists()


def test_a_real_scheduler_passes_the_probe_and_a_worker_address_is_refused():
    from distributed import LocalCluster

    from workbench.sweep.scheduler import connect

    with LocalCluster(n_workers=1, processes=False, dashboard_address=None, protocol="tcp") as cluster:
        client = connect(cluster.scheduler_address)
        try:
            assert client.scheduler_info()["type"] == "Scheduler"
        finally:
            client.close()
        worker = next(iter(cluster.scheduler_info["workers"]))
        with pytest.raises(InputError, match="argument --scheduler: "):
            connect(worker, timeout=3.0)


def test_the_probe_reads_a_real_dask_handshake_byte_for_byte():
    """Independent truth: the bytes a real scheduler sends are what the probe decodes."""
    from distributed import LocalCluster

    from workbench.sweep.scheduler import _frames, host_port

    with LocalCluster(n_workers=0, processes=False, dashboard_address=None, protocol="tcp") as cluster:
        with socket.create_connection(host_port(cluster.scheduler_address), timeout=5) as sock:
            sock.settimeout(5)
            (size,) = struct.unpack("<Q", sock.recv(8))
            body = b""
            while len(body) < size:
                body += sock.recv(size - len(body))
    import msgpack

    message = msgpack.unpackb(_frames(body)[0], raw=False)
    assert message["python"][:2] == list(sys.version_info[:2]) and "compression" in message


# ---------------------------------------------------------------- items 8 and 9: Parquet; refusals write nothing


def test_parquet_sweep_and_report_only_work_end_to_end(tmp_path, cli):
    """The attack: --format parquet ran all runs, then exited 2 with 'not a sweep folder (needs
    sweep.json and runs.csv)'; --report-only on that folder failed the same way."""
    pytest.importorskip("pyarrow")
    spec, out = _spec(tmp_path, SMALL, "small.toml"), tmp_path / "pq"
    r = cli("sweep", str(spec), "--out", str(out), "--format", "parquet", "--workers", "1")
    assert r.returncode == 0, r.stderr
    assert "6 ok, 0 failed" in r.stdout and f"wrote {out / 'report.md'}" in r.stdout
    summary = pd.read_csv(out / "summary.csv")
    assert summary["runs"].sum() == 6 and not (out / "runs.csv").exists()
    (out / "report.md").unlink()
    r = cli("sweep", str(spec), "--out", str(out), "--report-only")
    assert r.returncode == 0, r.stderr
    assert "6 of 6 runs present (6 ok, 0 failed)" in (out / "report.md").read_text(encoding="utf-8")


def test_parquet_resume_retries_failed_runs_and_drops_duplicate_parts(tmp_path):
    pytest.importorskip("pyarrow")
    from workbench.sweep.engine import run_sweep

    spec, out = _spec(tmp_path, SMALL, "small.toml"), tmp_path / "pq"
    run_sweep(spec, out, workers=1, fmt="parquet")
    part = sorted((out / "runs").glob("part-*.parquet"))[0]
    df = pd.read_parquet(part)
    df.loc[df.index[0], "status"] = "failed"
    df.to_parquet(out / "runs" / "part-1-000001.parquet", index=False)   # a duplicate of the rows, one failed
    again = run_sweep(spec, out, workers=1, fmt="parquet", retry_failed=False)
    assert again.ok == 0 and any("removed" in n and "duplicate rows" in n for n in again.notes)
    runs = pd.concat([pd.read_parquet(p) for p in (out / "runs").glob("*.parquet")])
    assert runs["run_id"].is_unique and len(runs) == 6


def test_refusing_a_corrupt_runs_csv_leaves_sweep_json_untouched(tmp_path, cli):
    """The attack: refusing a runs.csv with a wrong header still rewrote sweep.json."""
    spec, out = _spec(tmp_path, SMALL, "small.toml"), tmp_path / "out"
    assert cli("sweep", str(spec), "--out", str(out), "--workers", "1", "--limit", "2", "--no-report").returncode == 0
    runs = out / "runs.csv"
    runs.write_text("garbage,header\n" + runs.read_text(encoding="utf-8").split("\n", 1)[1], encoding="utf-8")
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in out.iterdir()}
    time.sleep(0.01)
    r = cli("sweep", str(spec), "--out", str(out), "--workers", "1", "--no-report")
    assert r.returncode == 2
    assert r.stderr.strip() == f"error: {runs}: line 1: header differs from this sweep's columns; pass --force to start again"
    assert {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in out.iterdir()} == before


@pytest.mark.parametrize("text,where", [
    ('{"spec": "x", "spec_key": ', "line 1, column 27: not valid JSON (Expecting value)"),
    ("[1, 2]", "must hold a JSON object, not list"),
    ("\xff\xfe", "not valid JSON"),
])
def test_a_corrupt_sweep_json_is_one_located_line_for_the_sweep_and_its_report(tmp_path, text, where):
    from workbench.sweep.engine import run_sweep
    from workbench.sweep.report import write_report

    spec, out = _spec(tmp_path, SMALL, "small.toml"), tmp_path / "out"
    run_sweep(spec, out, workers=1, limit=1)
    (out / "sweep.json").write_text(text, encoding="utf-8")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    for attempt in (lambda: run_sweep(spec, out, workers=1), lambda: write_report(out)):
        with pytest.raises(InputError) as info:
            attempt()
        problem, = info.value.problems
        assert problem.source == str(out / "sweep.json") and where in str(problem)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_corrupt_sweep_json_gives_no_traceback_at_the_command_line(tmp_path, cli):
    """The attack: a corrupt sweep.json gave a JSONDecodeError traceback."""
    spec, out = _spec(tmp_path, SMALL, "small.toml"), tmp_path / "out"
    assert cli("sweep", str(spec), "--out", str(out), "--workers", "1", "--limit", "1", "--no-report").returncode == 0
    (out / "sweep.json").write_text('{"spec": "x", "spec_key": ', encoding="utf-8")
    for extra in (["--workers", "1"], ["--report-only"]):
        r = cli("sweep", str(spec), "--out", str(out), *extra)
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert r.stderr.strip() == (f"error: {out / 'sweep.json'}: line 1, column 27: not valid JSON (Expecting value); "
                                    "remove the folder or pass --force to start again")


def test_a_sweep_json_missing_keys_is_located_for_the_report(tmp_path):
    from workbench.sweep.engine import run_sweep
    from workbench.sweep.report import write_report

    spec, out = _spec(tmp_path, SMALL, "small.toml"), tmp_path / "out"
    run_sweep(spec, out, workers=1, limit=1)
    man = json.loads((out / "sweep.json").read_text())
    axes = man.pop("axes")
    del man["seed"]
    man["name"] = "../../../escaped"
    (out / "sweep.json").write_text(json.dumps(man))
    with pytest.raises(InputError) as info:
        write_report(out)
    assert sorted(p.location for p in info.value.problems) == ["axes", "seed"]
    man["axes"], man["seed"] = axes, 3
    (out / "sweep.json").write_text(json.dumps(man))
    written = write_report(out)
    assert all(p.parent == out for p in written) and not (tmp_path.parent / "escaped.png").exists()


# ---------------------------------------------------------------- item 16: every skipped entry has a row
def _csv_rows(path: Path) -> dict[str, dict[str, str]]:
    import csv

    with open(path, encoding="utf-8") as fh:
        return {r["submission"]: r for r in csv.DictReader(fh)}


def test_every_skipped_entry_of_a_submission_folder_gets_a_row_with_its_reason(tmp_path, monkeypatch):
    """The attack: grade skipped dotfiles and symlinked folders silently; a FIFO hung it forever."""
    from workbench.grading.grade import grade_class

    subs = tmp_path / "subs"
    (subs / "group").mkdir(parents=True)
    starter = (HEADING / "starter.toml").read_text(encoding="utf-8")
    (subs / "alice.toml").write_text(starter, encoding="utf-8")
    (subs / ".bob.toml").write_text(starter, encoding="utf-8")
    (subs / ".git").mkdir()
    (subs / ".git" / "x.toml").write_text(starter, encoding="utf-8")
    (subs / "notes.txt").write_text("hello", encoding="utf-8")
    (subs / "linked").symlink_to(tmp_path, target_is_directory=True)
    (subs / "locked").mkdir()
    os.mkfifo(subs / "fifo.toml")
    real_scandir = os.scandir

    def scandir(path="."):
        if isinstance(path, (str, os.PathLike)) and Path(path).name == "locked":
            raise PermissionError(13, "Permission denied", str(path))
        return real_scandir(path)

    monkeypatch.setattr(os, "scandir", scandir)
    result = grade_class(HEADING, [subs], tmp_path / "out", workers=1, figures=False)
    graded = {g.submission.id: g.submission.status for g in result.graded}
    assert graded == {"alice.toml": "valid", "fifo.toml": "not_regular"}
    rows = _csv_rows(tmp_path / "out" / "summary.csv")
    skipped = {k: r["reason"] for k, r in rows.items() if r["status"] == "skipped"}
    assert skipped == {
        ".bob.toml": "hidden file (the name starts with '.'): not looked at",
        ".git/": "hidden folder (the name starts with '.'): not looked at",
        "group/": "empty folder: nothing to grade",
        "linked/": "symbolic link to a folder: not followed",
        "locked": "folder cannot be listed (Permission denied)",
        "notes.txt": "not a rule base ('.txt'; a submission is a .toml or .fis file)",
    }
    assert all(r["rank"] == "" and r["score"] == "" for k, r in rows.items() if k in skipped)
    assert "6 other entries of the submission folders were not graded" in (tmp_path / "out" / "leaderboard.md").read_text()


def test_a_fifo_named_as_a_submission_is_refused_without_blocking(tmp_path, cli):
    fifo = tmp_path / "subs" / "fifo.toml"
    fifo.parent.mkdir()
    os.mkfifo(fifo)
    (tmp_path / "subs" / "a.toml").write_text((HEADING / "starter.toml").read_text(encoding="utf-8"), encoding="utf-8")
    r = cli("grade", str(HEADING), str(tmp_path / "subs"), "--workers", "1", "--no-figures", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert "fifo.toml  (not_regular: is a named pipe (FIFO), not a regular file" in r.stdout


def test_feedback_of_an_earlier_class_is_removed_and_foreign_files_are_left_with_a_note(tmp_path):
    """The attack: feedback folders of an earlier class stayed in --out after grading another."""
    from workbench.grading.grade import grade_class

    starter = (HEADING / "starter.toml").read_text(encoding="utf-8")
    first, second, out = tmp_path / "a", tmp_path / "b", tmp_path / "out"
    for folder, names in ((first, ("alice", "bob")), (second, ("carol",))):
        folder.mkdir()
        for n in names:
            (folder / f"{n}.toml").write_text(starter, encoding="utf-8")
    grade_class(HEADING, [first], out, workers=1, figures=False, teacher=True)
    assert {p.name for p in (out / "submissions").iterdir()} == {"alice.toml", "bob.toml"}
    (out / "submissions" / "mine").mkdir()
    (out / "submissions" / "mine" / "notes.md").write_text("the teacher's own notes")
    (out / "submissions" / "bob.toml" / "extra.txt").write_text("added by hand")
    result = grade_class(HEADING, [second], out, workers=1, figures=False)
    assert {p.name for p in (out / "submissions").iterdir()} == {"carol.toml", "mine", "bob.toml"}
    assert sorted(p.name for p in (out / "submissions" / "bob.toml").iterdir()) == ["extra.txt"]
    assert not (out / "teacher").exists()      # the earlier grading's teacher file went with it
    assert (out / "submissions" / "mine" / "notes.md").read_text() == "the teacher's own notes"
    notes = "\n".join(result.notes)
    assert "removed the feedback of 2 submission(s) of an earlier grading that are not in this one: alice.toml, bob.toml" in notes
    assert "also holds bob.toml, mine, not written by workbench grade" in notes
    assert set(json.loads((out / "grade.json").read_text())["files"]) == {
        "leaderboard.html", "leaderboard.md", "summary.csv", "submissions/carol.toml/feedback.html",
        "submissions/carol.toml/feedback.json", "submissions/carol.toml/feedback.md"}


# ---------------------------------------------------------------- item 10: ENOSPC leaves no partial feedback
def test_disk_full_while_grading_leaves_the_previous_outputs_and_names_the_file(tmp_path, monkeypatch):
    """The attack: disk full during grade left partial feedback and named no file."""
    import errno

    from workbench.grading import output as output_mod
    from workbench.grading.grade import grade_class

    subs, out = tmp_path / "subs", tmp_path / "out"
    subs.mkdir()
    (subs / "alice.toml").write_text((HEADING / "starter.toml").read_text(encoding="utf-8"), encoding="utf-8")
    grade_class(HEADING, [subs], out, workers=1, figures=False)
    before = {p.relative_to(out).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    (subs / "bob.toml").write_text((HEADING / "starter.toml").read_text(encoding="utf-8"), encoding="utf-8")
    real = output_mod.write_atomic
    calls = []

    def full_disk(path, write, mode="w"):
        calls.append(path)

        def fill(fh):
            if len(calls) == 3:   # the third file of the grading: half written when the disk is full
                fh.write(b"partial" if "b" in mode else "partial")
                raise OSError(errno.ENOSPC, "No space left on device")
            write(fh)

        return real(path, fill, mode)

    monkeypatch.setattr(output_mod, "write_atomic", full_disk)
    with pytest.raises(OSError) as info:
        grade_class(HEADING, [subs], out, workers=1, figures=False)
    assert info.value.errno == errno.ENOSPC
    assert info.value.filename == str(out / "submissions" / "alice.toml" / "feedback.json")
    assert "No space left on device; nothing was changed in" in info.value.strerror
    after = {p.relative_to(out).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before          # no partial feedback, no staging folder, no lock left behind


# ---------------------------------------------------------------- item 11: every QP failure is a failure
def test_an_infeasible_margin_is_refused_with_located_lines_and_osqp_prints_nothing(tmp_path, cli):
    """The attack: margin = 100 passed validation, OSQP printed 'ERROR in osqp_update_data_vec'
    21 times, the robot never moved, qp_status read 1 and the run read status ok."""
    r = cli("run", "scenarios/paper.toml", "-c", "mpc_qp", "--set", "mpc_qp.qp.margin=100.0", "-o", str(tmp_path / "run"))
    assert r.returncode == 2 and "osqp" not in (r.stdout + r.stderr).lower().replace("osqp's", "")
    assert r.stderr.splitlines() == [
        "error: options of controller 'mpc_qp': mpc.qp.margin: must be below S_max = 0.5 m/s and Ω_max = 13 rad/s, got 100",
        "error: options of controller 'mpc_qp': mpc.qp.margin: must be at most β_max·Ts/(2 + D/2) = 0.14717 so that "
        "every QP of the run has a solution (docs/mpc.md), got 100"]
    assert not (tmp_path / "run").exists()


def _qp_context(margin: float, wheels=(0.0, 0.0), **qp):
    from workbench.controllers import ControllerContext
    from workbench.scenario import load_scenario

    sc = load_scenario(ROOT / "scenarios" / "paper.toml").scenario
    ref = sc.reference()
    return ControllerContext(sc.robot, sc.simulation.ts, ref, {"qp.margin": margin, **{f"qp.{k}": v for k, v in qp.items()}},
                             "test", wheels)


def test_the_feasibility_condition_is_exact_against_osqp_itself():
    """Independent truth: OSQP's own verdict on the first QP from the worst previous command
    (at both limits at once) flips where m·(2 + D/2) = β_max·Ts says it does."""
    import numpy as np

    from workbench.mpc.qp import ACCEPTED, BoxQP, first_move_slack
    from workbench.mpc.settings import QPSettings
    from workbench.robot import RobotParams

    rb, ts, h = RobotParams(), 0.1, 3
    a, largest = 0.5 * rb.axle_length, rb.max_wheel_acceleration * ts / (2 + 0.5 * rb.axle_length)
    prev_v, prev_w = rb.s_max, rb.omega_max                       # the corner of the real limits
    wheels = (prev_v + a * prev_w, prev_v - a * prev_w)
    for m, feasible in ((0.98 * largest, True), (1.02 * largest, False)):
        assert (first_move_slack(wheels, rb, ts, m) >= 0) is feasible
        qs = QPSettings(margin=m, max_iter=20000)
        qp = BoxQP(h, rb.axle_length, qs)
        vff, wff = np.full(h, prev_v), np.full(h, prev_w)           # feedforward at the corner: u = 0 is the command
        centre = np.concatenate((vff, wff, np.diff(vff + a * wff, prepend=wheels[0]), np.diff(vff - a * wff, prepend=wheels[1])))
        width = np.concatenate((np.full(h, rb.s_max - m), np.full(h, rb.omega_max - m),
                                np.full(2 * h, rb.max_wheel_acceleration * ts - m)))
        sol = qp.solve(np.eye(2 * h), np.zeros(2 * h), centre - width, centre + width)
        assert (sol.status in ACCEPTED) is feasible, (m, sol.text)


def test_initial_wheel_speeds_no_qp_can_leave_are_refused_at_build():
    from workbench.controllers import build

    with pytest.raises(InputError, match=r"test: initial.wheel_speeds \(of the scenario\): wheel speeds \(30, 30\) m/s"):
        build("mpc_qp", _qp_context(1e-4, (30.0, 30.0)))
    build("mpc_qp", _qp_context(1e-4, (0.55, 0.55)))     # just above S_max, but back within one step: accepted
    with pytest.raises(InputError, match="must be at least OSQP's tolerance"):
        build("mpc_qp", _qp_context(0.0))


def test_a_qp_osqp_does_not_solve_fails_the_run_and_its_row(tmp_path):
    """Every solver failure is a failure: the sweep row is status failed with OSQP's status, and
    no command is ever taken from an unsolved problem."""
    from workbench.sweep.engine import run_sweep

    spec = _spec(tmp_path, f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["mpc_qp"]\n'
                           '[set]\n"scenario.simulation.duration" = 1.0\n[[axes]]\nlocation = "controllers.mpc_qp.qp.max_iter"\n'
                           "values = [4000, 1]\n")
    s = run_sweep(spec, tmp_path / "out", workers=1)
    runs = pd.read_csv(tmp_path / "out" / "runs.csv").set_index("controllers.mpc_qp.qp.max_iter")
    assert (s.ok, s.failed) == (1, 1)
    assert runs.loc[1, "status"] == "failed"
    assert runs.loc[1, "error"].startswith("SimulationError: mpc_qp: OSQP did not solve the QP at step 0 (t = 0 s): "
                                           "maximum iterations reached")
    assert runs.loc[4000, "status"] == "ok"


def test_a_sweep_axis_value_that_makes_the_qp_infeasible_is_located_before_anything_runs(tmp_path):
    from workbench.sweep.plan import plan
    from workbench.sweep.spec import read_spec

    spec = _spec(tmp_path, f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["mpc_qp"]\n'
                           '[[axes]]\nlocation = "controllers.mpc_qp.qp.margin"\nvalues = [1e-4, 100.0]\n')
    with pytest.raises(InputError) as info:
        plan(read_spec(spec))
    assert {p.location for p in info.value.problems} == {"axes[0].values[1]"}
    assert all("mpc.qp.margin" in p.message for p in info.value.problems)


def test_control_optimal_reports_a_failed_solve_instead_of_returning_its_inputs(monkeypatch):
    import control.optimal as opt
    import numpy as np

    from workbench.errors import SimulationError
    from workbench.mpc import optimal

    class Failed:
        success, message, inputs = False, "Iteration limit reached", np.zeros((2, 5))

    monkeypatch.setattr(opt, "solve_ocp", lambda *a, **k: Failed())
    eye = np.stack([np.eye(3)] * 4)
    with pytest.raises(SimulationError, match="did not solve the horizon problem: Iteration limit reached"):
        optimal.solve_optimal(eye, np.zeros((4, 3, 2)), np.eye(3), np.eye(2), np.eye(3) * 0.5, np.zeros(3), 0.1)


# ---------------------------------------------------------------- item 10: report staging folders
REPORT = """
[report]
name = "small"
title = "Small"
scenarios = ["line.toml"]
figures = ["paths", "errors"]
[[controllers]]
type = "kanayama"
"""


def _report_spec(folder: Path) -> Path:
    (folder / "line.toml").write_text(LINE.format(duration=60.0), encoding="utf-8")
    (folder / "small.toml").write_text(REPORT, encoding="utf-8")
    return folder / "small.toml"


def test_a_report_killed_with_minus_9_leaves_a_staging_folder_the_next_report_removes(tmp_path):
    """The attack: a report killed with -9 left its .NAME.xxxx temp folder behind for good."""
    from workbench.report.build import build_report

    spec, out = _report_spec(tmp_path), tmp_path / "rep"
    code = ("import sys, time\nfrom pathlib import Path\nfrom workbench.report import build as b\n"
            "real = b.write_report\n"
            "def slow(folder, *a, **k):\n    print('staging', folder, flush=True)\n    time.sleep(120)\n"
            "b.write_report = slow\nb.build_report(sys.argv[1], sys.argv[2])\n")
    proc = subprocess.Popen([sys.executable, "-c", code, str(spec), str(out)], stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert line.startswith("staging "), line
        left = Path(line.split(" ", 1)[1].strip())
        assert left.is_dir() and left.name.startswith(f".rep.tmp-{proc.pid}-")
    finally:
        proc.kill()
        proc.wait()
    assert left.exists()                                   # what kill -9 leaves
    old_style = tmp_path / ".rep.abcd1234"                 # an older version's folder, untouched for two hours
    old_style.mkdir()
    os.utime(old_style, (time.time() - 7200, time.time() - 7200))
    recent = tmp_path / ".rep.wxyz5678"                    # maybe another report running now: kept
    recent.mkdir()
    other = tmp_path / ".rep-notes"                        # not ours at all: kept
    other.mkdir()
    build_report(spec, out)
    assert not left.exists() and not old_style.exists() and recent.exists() and other.exists()


def test_report_folders_get_the_umask_not_0700(tmp_path):
    """The attack: report folders were created with mode 0700."""
    from workbench.report.build import build_report

    old = os.umask(0o022)
    try:
        build_report(_report_spec(tmp_path), tmp_path / "rep")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "rep").stat().st_mode) == 0o755


def test_a_tampered_or_escaping_artifact_of_the_previous_report_is_drawn_again(tmp_path):
    """The report trusts its previous folder for unchanged figures only when their bytes still
    have the recorded hash and their names stay inside the report."""
    from workbench.report.build import build_report

    spec, out = _report_spec(tmp_path), tmp_path / "rep"
    build_report(spec, out)
    man = json.loads((out / "manifest.json").read_text())
    name, art = next((n, a) for n, a in man["artifacts"].items() if any(f.endswith(".png") for f in a["files"]))
    png = next(f for f in art["files"] if f.endswith(".png"))
    original = (out / png).read_bytes()
    (out / png).write_bytes(b"\x89PNG tampered")
    again = build_report(spec, out)
    assert (out / png).read_bytes() == original            # drawn again, not copied
    man = json.loads((out / "manifest.json").read_text())
    secret = tmp_path / "secret.png"
    secret.write_bytes(b"secret")
    man["artifacts"][name]["files"] = [str(secret)]
    man["artifacts"][name]["sha256"] = {str(secret): sha256_text(b"secret")}
    (out / "manifest.json").write_text(json.dumps(man))
    build_report(spec, out)
    assert not any(p.read_bytes() == b"secret" for p in out.rglob("*") if p.is_file())
    assert again.files


# ---------------------------------------------------------------- the same classes elsewhere
def test_a_scheduler_without_workers_is_refused_and_a_cluster_that_loses_them_stops(monkeypatch):
    """Tasks sent to a cluster with no worker would wait forever."""
    from distributed import Client, LocalCluster

    from workbench.errors import SimulationError
    from workbench.sweep import engine
    from workbench.sweep.plan import Task

    with LocalCluster(n_workers=0, processes=False, dashboard_address=None, protocol="tcp") as cluster:
        with pytest.raises(InputError, match="has no workers; start some"):
            engine.run_tasks([], scheduler=cluster.scheduler_address)
        monkeypatch.setattr(engine, "NO_WORKERS_S", 0.5)
        task = Task("0123456789abcdef", 0, 0, "kanayama", {}, {}, {}, {}, "", "")
        with Client(cluster) as client:
            with pytest.raises(SimulationError, match="has had no worker for 0.5 s; 1 queued run"):
                list(engine._dask(client, [task], False, 1, 1))


def test_a_full_disk_in_any_atomic_write_names_the_file(tmp_path, monkeypatch):
    import errno

    from workbench import files

    target = tmp_path / "runs.csv"

    def fill(fh):
        fh.write("half")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError) as info:
        files.write_atomic(target, fill)
    assert (info.value.errno, info.value.filename) == (errno.ENOSPC, str(target))
    assert list(tmp_path.iterdir()) == []


def test_a_sweep_whose_every_run_failed_exits_1_with_a_warning(tmp_path, cli):
    spec = _spec(tmp_path, f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["mpc_qp"]\n'
                           '[options.mpc_qp]\n"qp.max_iter" = 1\n[report]\nkind = "none"\n')
    r = cli("sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1")
    assert r.returncode == 1, r.stderr
    assert "0 ok, 1 failed" in r.stdout
    assert "warning: 1 run(s) failed (status = failed in runs.csv, with the error); the first: SimulationError: " \
           "mpc_qp: OSQP did not solve the QP at step 0" in r.stderr


def test_runs_of_a_previous_report_whose_csv_was_edited_are_computed_again(tmp_path):
    """The report reused runs by their key from the previous runs.csv/steps.csv: an edited file
    would have been reported as this run's result."""
    from workbench.report.build import build_report

    spec, out = _report_spec(tmp_path), tmp_path / "rep"
    build_report(spec, out)
    assert build_report(spec, out).reused                        # unchanged: reused
    steps = (out / "steps.csv").read_text(encoding="utf-8").splitlines()
    steps[5] = steps[5].replace(",", ",9", 5)
    (out / "steps.csv").write_text("\n".join(steps) + "\n", encoding="utf-8")
    again = build_report(spec, out)
    assert not again.reused and again.computed


def test_grading_and_mpc_modules_import_in_one_direction():
    """The circles feedback → submission → diff → feedback and controllers/mpc ↔ mpc/qp are gone
    (imports at any level count: a function-level import hides a circle, it does not remove it)."""
    import ast

    pkg = ROOT / "workbench"
    names = {"grading/feedback.py", "grading/submission.py", "grading/diff.py", "grading/grade.py", "grading/rubric.py",
             "grading/output.py", "grading/measures.py", "controllers/mpc.py", "mpc/qp.py", "mpc/settings.py"}
    module = {n: "workbench." + n[:-3].replace("/", ".") for n in names}
    edges = {}
    for n in names:
        found = set()
        for node in ast.walk(ast.parse((pkg / n).read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                found.add(node.module)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
        edges[module[n]] = {m for m in found if m in module.values() and m != module[n]}

    def reaches(start, goal, seen=()):
        return any(m == goal or (m not in seen and reaches(m, goal, (*seen, m))) for m in edges.get(start, ()))

    circles = sorted(m for m in edges if reaches(m, m))
    assert circles == []


def test_parquet_resume_drops_orphan_and_second_step_blocks(tmp_path):
    pytest.importorskip("pyarrow")
    from workbench.sweep.engine import run_sweep

    spec, out = _spec(tmp_path, SMALL, "small.toml"), tmp_path / "pq"
    run_sweep(spec, out, workers=1, fmt="parquet")
    parts = sorted((out / "steps").glob("part-*.parquet"))
    steps = pd.concat([pd.read_parquet(p) for p in parts])
    orphan = steps[steps["run_id"] == steps["run_id"].iloc[0]].assign(run_id="00000000deadbeef")
    pd.concat([steps, orphan]).to_parquet(out / "steps" / "part-9-000001.parquet", index=False)   # a second copy
    again = run_sweep(spec, out, workers=1, fmt="parquet")
    assert again.ok == 0 and any("duplicate or orphan step rows" in n for n in again.notes)
    after = pd.concat([pd.read_parquet(p) for p in (out / "steps").glob("*.parquet")])
    assert len(after) == len(steps) and not after.duplicated(["run_id", "step"]).any()


@pytest.mark.parametrize("axis,message", [
    ('random = "uniform"\nlow = -1e308\nhigh = 1e308', "axes[0].high: high − low must be a finite number"),
    ('random = "integers"\nlow = 0.5\nhigh = 3.0', "axes[0].low: an integers axis needs a whole number"),
    ('random = "integers"\nlow = -1e30\nhigh = 3.0', "axes[0].low: an integers axis needs a whole number"),
])
def test_random_axis_bounds_numpy_cannot_draw_from_are_located(tmp_path, axis, message):
    """These bounds passed the checks and then crashed the sweep mid-run (OverflowError, ValueError)."""
    from workbench.sweep.plan import plan
    from workbench.sweep.spec import read_spec

    spec = _spec(tmp_path, f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama"]\n'
                           f'[[axes]]\nlocation = "controllers.kanayama.kx"\n{axis}\n[report]\nkind = "box"\n')
    with pytest.raises(InputError) as info:
        plan(read_spec(spec))
    assert any(message in str(p) for p in info.value.problems), str(info.value)


def test_a_combination_of_valid_values_the_scenario_refuses_is_a_failed_row_located_in_the_spec(tmp_path):
    """Each axis value is checked alone before anything runs; a point whose values are each valid
    but whose combination is not is recorded with its reason (the batch goes on), not a crash."""
    from workbench.scenario import MAX_STEPS
    from workbench.sweep.engine import run_sweep

    long = MAX_STEPS * 0.0005 * 1.1          # too many steps at ts = 0.0005 only
    spec = _spec(tmp_path, f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama"]\n'
                           f'[[axes]]\nlocation = "scenario.simulation.duration"\nvalues = [1.0, {long}]\n'
                           '[[axes]]\nlocation = "scenario.simulation.ts"\nvalues = [0.1, 0.0005]\n')
    s = run_sweep(spec, tmp_path / "out", workers=1)
    runs = pd.read_csv(tmp_path / "out" / "runs.csv")
    bad = runs[runs["status"] == "failed"]
    assert (s.ok, s.failed) == (3, 1) and len(bad) == 1
    assert bad["error"].iloc[0].startswith(f"InputError: {spec}: point 3 (")
    assert "more than the" in bad["error"].iloc[0]


def test_the_progress_ends_at_the_exact_count_once_every_task_was_made(tmp_path):
    """Tasks are made lazily, so the total starts as the spec's upper bound (8: samson does not
    depend on kx) and ends at the runs actually made (6)."""
    from workbench.sweep.engine import run_sweep

    seen = []
    s = run_sweep(_spec(tmp_path, SMALL, "small.toml"), tmp_path / "out", workers=1, progress=seen.append)
    assert seen[0].total == 8 and (seen[-1].total, seen[-1].remaining) == (6, 0) and s.tasks == 6
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["tasks"] == 6
