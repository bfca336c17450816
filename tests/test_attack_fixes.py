"""Regression tests of the defects the attack re-run (``tools/attack.py``) found on merged main.

Each test reproduces the harness case's input (named in its docstring) and checks the behaviour
against what the input itself implies: the path a hostile name points at stays empty, a spec's
columns are distinct, a problem count equals the number of bad keys written, and so on.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import ROOT, run_cli
from workbench.check import check_files
from workbench.errors import InputError
from workbench.files import slug
from workbench.outputs import default_out

SCEN = """name = "s"
[trajectory]
name = "paper_eq30"
[simulation]
ts = 0.1
duration = 3.0
[initial]
pose = [1.1, 0.8, 0.0]
wheel_speeds = [0.0, 0.0]
[robot]
wheel_radius = 0.02
axle_length = 0.07692307692307693
max_wheel_speed = 25.0
max_wheel_acceleration = 3.0
"""


def _sweep(tmp: Path, axes: str) -> Path:
    (tmp / "s.toml").write_text(SCEN, encoding="utf-8")
    spec = tmp / "w.toml"
    spec.write_text(f'name = "w"\nscenario = "s.toml"\ncontrollers = ["kanayama"]\n{axes}', encoding="utf-8")
    return spec


def _errors(*paths: Path) -> list[str]:
    _, errors = check_files(list(paths))
    return [str(p) for p in errors]


# ---------------------------------------------------------------- names-report-abs

@pytest.mark.parametrize("name", ["/any/absolute/ABSOLUTE", "../../../escaped", "a/b", "..", "CON"])
def test_default_output_folders_never_leave_the_current_folder(name, tmp_path, monkeypatch):
    """Every command's default folder is made from the user's name by one rule: under the
    current folder, with the name as exactly one safe path component."""
    monkeypatch.chdir(tmp_path)
    for command in ("report", "run", "stability", "sweep", "grade"):
        out = default_out(command, name)
        assert out.is_relative_to(tmp_path)
        assert slug(name) in out.parts and name not in out.parts
        assert ".." not in out.relative_to(tmp_path).parts


def test_report_named_with_an_absolute_path_writes_under_the_current_folder(tmp_path):
    """`workbench report SPEC` (no --out) with `[report] name = "<abs path>"` used to write a whole
    report at that absolute path."""
    target = tmp_path / "canary" / "ABSOLUTE"
    spec = tmp_path / "r.toml"
    spec.write_text(f"""[report]
name = "{target}"
title = "t"
scenarios = ["{ROOT / 'scenarios' / 'paper.toml'}"]
metrics = ["total_error"]
tables = ["metrics"]
figures = []

[[controllers]]
label = "k"
type = "kanayama"
""", encoding="utf-8")
    work = tmp_path / "work"
    work.mkdir()
    res = run_cli("report", str(spec), cwd=work)
    assert res.returncode == 0, res.stderr
    assert not target.exists() and not target.parent.exists()
    assert (work / "reports" / slug(str(target)) / "report.md").is_file()


# ---------------------------------------------------------------- grid-folder-runs-report-only

def test_report_only_refuses_a_runs_csv_without_the_sweeps_columns(tmp_path):
    """A runs.csv replaced by another file: `--report-only` gave `KeyError: 'status'`."""
    spec = _sweep(tmp_path, '[[axes]]\nlocation = "start.distance"\nvalues = [0.0, 0.5]\n')
    out = tmp_path / "out"
    assert run_cli("sweep", str(spec), "-o", str(out), "--workers", "1", "--no-report").returncode == 0
    (out / "runs.csv").write_text("garbage,header\n1,2\n", encoding="utf-8")
    res = run_cli("sweep", str(spec), "-o", str(out), "--report-only")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {out / 'runs.csv'}: line 1: lacks the columns run_id")
    assert not (out / "report.md").exists()


def test_report_only_refuses_runs_that_do_not_parse(tmp_path):
    from workbench.sweep.report import write_report

    spec = _sweep(tmp_path, '[[axes]]\nlocation = "start.distance"\nvalues = [0.0, 0.5]\n')
    out = tmp_path / "out"
    assert run_cli("sweep", str(spec), "-o", str(out), "--workers", "1", "--no-report").returncode == 0
    header = (out / "runs.csv").read_text(encoding="utf-8").splitlines()[0]
    (out / "runs.csv").write_text(header + "\n" + '"unclosed,1,2\n' * 3, encoding="utf-8")
    with pytest.raises(InputError) as err:
        write_report(out)
    assert str(err.value.problems[0]).startswith(f"{out / 'runs.csv'}: cannot be read as this sweep's results")


# ---------------------------------------------------------------- grid-label-dup (and a label named like a column)

def test_two_axes_with_one_column_are_refused(tmp_path):
    spec = _sweep(tmp_path, '[[axes]]\nlocation = "start.distance"\nlabel = "a"\nvalues = [1.0]\n'
                            '[[axes]]\nlocation = "start.bearing"\nlabel = "a"\nvalues = [1.0]\n')
    assert _errors(spec) == [f"{spec}: axes[1].label: column 'a' is also axes[0]'s; give each axis its own label"]


@pytest.mark.parametrize("label", ["status", "run_id", "total_error", "x0", "version_numpy", "params"])
def test_an_axis_column_that_every_sweep_writes_is_refused(label, tmp_path):
    """An axis labelled `status` overwrote the run's status in runs.csv (the row is built from the
    fixed columns, then the axis values, then the metrics and scenario values)."""
    spec = _sweep(tmp_path, f'[[axes]]\nlocation = "start.distance"\nlabel = "{label}"\nvalues = [1.0]\n')
    assert _errors(spec) == [f"{spec}: axes[0].label: column '{label}' is one every sweep writes itself; "
                             "give the axis another label"]


def test_an_axis_may_name_the_scenario_column_it_sets(tmp_path):
    """sweeps/sampling_time.toml: `scenario.simulation.ts` labelled `ts` (the value recorded there is the same)."""
    spec = _sweep(tmp_path, '[[axes]]\nlocation = "scenario.simulation.ts"\nlabel = "ts"\nvalues = [0.05, 0.1]\n')
    assert _errors(spec) == []


# ---------------------------------------------------------------- cli-sweep-workers-huge

def test_local_workers_are_bounded(monkeypatch):
    """`--workers 100000` started a LocalCluster of 100 000 processes."""
    from workbench.sweep import engine

    with pytest.raises(InputError) as err:
        engine._Execution(100_000, None, True, 5.0)
    assert str(err.value.problems[0]).startswith(f"argument --workers: at most {engine.MAX_LOCAL_WORKERS} local worker")
    started = []
    monkeypatch.setattr(engine, "local_cluster", lambda n, processes: started.append(n) or (None, None))
    ex = engine._Execution(engine.MAX_LOCAL_WORKERS, None, True, 5.0)
    ex.start(3)
    assert started == [3] and ex.workers == 3   # never more processes than tasks


def test_workers_cap_is_a_located_cli_error(tmp_path):
    spec = _sweep(tmp_path, '[[axes]]\nlocation = "start.distance"\nvalues = [0.0, 0.5]\n')
    res = run_cli("sweep", str(spec), "-o", str(tmp_path / "out"), "--workers", "100000")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().startswith("error: argument --workers: at most")


# ---------------------------------------------------------------- grid-scheduler-addr-tcp://aaa…

@pytest.mark.parametrize("address", ["tcp://" + "a" * 300 + ":1", "tcp://" + "a" * 64 + ".org:1", "tcp://a..b:8786",
                                     "tcp://" + ".".join(["abcd"] * 60) + ":1"])
def test_scheduler_host_names_the_resolver_cannot_take_are_refused(address):
    """A 300-character host name raised `UnicodeError: label too long` from getaddrinfo."""
    from workbench.sweep.scheduler import host_port, probe

    with pytest.raises(ValueError, match="does not name a host"):
        host_port(address)
    with pytest.raises(InputError):
        probe(address, 1.0)


def test_scheduler_host_names_that_are_fine_are_kept():
    from workbench.sweep.scheduler import host_port

    assert host_port("tcp://" + "a" * 63 + ".example.org:8786") == ("a" * 63 + ".example.org", 8786)
    assert host_port("tcp://[fe80::1]:1") == ("fe80::1", 1)
    assert host_port("r\u00e9seau.example:2") == ("r\u00e9seau.example", 2)


# ---------------------------------------------------------------- files-many-keys

def test_every_unknown_key_of_a_large_file_is_one_problem(tmp_path):
    """60 000 unknown keys made `check` run for minutes (a quadratic duplicate test); each key is
    still exactly one problem, at its own location."""
    path = tmp_path / "x.toml"
    n = 20_000
    path.write_text(SCEN + "".join(f"k{i} = {i}\n" for i in range(n)), encoding="utf-8")
    errors = _errors(path)
    assert len(errors) == n
    assert len(set(errors)) == n
    assert errors[0] == f"{path}: robot.k0: unknown key 'k0'"


def test_one_bad_value_is_reported_once(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(SCEN.replace("ts = 0.1", 'ts = "fast"'), encoding="utf-8")
    errors = _errors(path)
    assert len(errors) == 1 and errors[0].startswith(f"{path}: simulation.ts:")


# ---------------------------------------------------------------- values-eval-sigma-huge

TIPPER = (ROOT / "rulebases" / "examples" / "tipper.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize("engine", ["fast", "exact", "skfuzzy"])
def test_a_huge_gaussian_sigma_is_its_limit_not_an_overflow(engine, tmp_path):
    """gaussmf sigma = 1e308 raised `OverflowError: Numerical result out of range` (Python float
    arithmetic); its limit is membership 1 everywhere, the same as a flat trapezoid over the universe."""
    huge = tmp_path / "huge.toml"
    huge.write_text(TIPPER.replace("terms.poor = {shape = \"gaussmf\", params = [0.0, 1.5]}",
                                   "terms.poor = {shape = \"gaussmf\", params = [0.0, 1e308]}"), encoding="utf-8")
    flat = tmp_path / "flat.toml"
    flat.write_text(TIPPER.replace("terms.poor = {shape = \"gaussmf\", params = [0.0, 1.5]}",
                                   "terms.poor = {shape = \"trapmf\", params = [0.0, 0.0, 10.0, 10.0]}"), encoding="utf-8")
    a = run_cli("eval", str(huge), "service=1", "food=2", "--engine", engine, "--json")
    b = run_cli("eval", str(flat), "service=1", "food=2", "--engine", engine, "--json")
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    import json

    assert json.loads(a.stdout)["outputs"]["tip"] == pytest.approx(json.loads(b.stdout)["outputs"]["tip"], abs=1e-9)
    assert "Warning" not in a.stderr


# ---------------------------------------------------------------- csv-run-header-only

@pytest.mark.parametrize("body", ["t,x,y\n", "t,x,y\n\n  \n"])
def test_a_csv_trajectory_with_only_its_header_is_one_located_line_and_no_warning(body, tmp_path):
    """numpy printed `UserWarning: loadtxt: input contained no data` before the error."""
    (tmp_path / "t.csv").write_text(body, encoding="utf-8")
    scen = tmp_path / "s.toml"
    scen.write_text(SCEN.replace('name = "paper_eq30"', 'name = "csv"\npath = "t.csv"'), encoding="utf-8")
    res = run_cli("run", str(scen), "-o", str(tmp_path / "out"))
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [f"error: {tmp_path / 't.csv'}: has no rows after its header t,x,y; need at least 5"]
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------- kill-sweep-par-1 (port 8787 taken)

def test_a_local_cluster_does_not_warn_when_port_8787_is_taken():
    """A second sweep on one machine printed distributed's `UserWarning: Port 8787 is already in use`."""
    import socket
    import warnings

    from workbench.sweep import engine

    holder = socket.socket()
    holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        holder.bind(("", 8787))
        holder.listen(1)
    except OSError:
        pass   # already taken by someone else: the same situation
    try:
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            cluster, client = engine.local_cluster(1, processes=False)
            try:
                assert client.submit(sum, [1, 2]).result() == 3
            finally:
                client.close()
                cluster.close()
        assert not [w for w in seen if "8787" in str(w.message) or "dashboard" in str(w.message).lower()]
    finally:
        holder.close()


# ---------------------------------------------------------------- grade-dir-named-toml

def test_an_empty_folder_among_submissions_gets_a_row(tmp_path):
    """A folder named `x.toml` (a hand-in gone wrong) vanished from summary.csv without a word."""
    from workbench.grading.submission import collect_all

    subs = tmp_path / "subs"
    (subs / "x.toml").mkdir(parents=True)
    (subs / "empty").mkdir()
    (subs / "full").mkdir()
    (subs / "full" / "a.toml").write_text("name = 'a'\n", encoding="utf-8")
    found, skipped, problems = collect_all([subs])
    assert [sid for sid, _ in found] == ["full/a.toml"]
    assert sorted((s.id, s.reason) for s in skipped) == [("empty/", "empty folder: nothing to grade"),
                                                         ("x.toml/", "empty folder: nothing to grade")]
    assert problems == []
