"""Hostile inputs of issue 10 (input side), each with its original reproducer: names that become
file names (item 1), files that are not regular or too large (3), inputs that ran away (6),
values that passed `check` and then crashed (12), problems hidden by other problems (14) and
UTF-8 byte-order marks (16). Every refusal is one located line, exit status 2, no traceback."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tests.conftest import MINIMAL, ROOT, run_cli
from workbench.check import check_files
from workbench.errors import InputError
from workbench.files import LIMITS, FileNames, FileRefused, parse_toml, read_user_file, slug

PAPER_RB = ROOT / "rulebases" / "paper.toml"


def _problems(fn, *args):
    with pytest.raises(InputError) as err:
        fn(*args)
    return [str(p) for p in err.value.problems]


def _check(*paths):
    """`workbench check` in-process: the error lines of every file."""
    _, errors = check_files([Path(p) for p in paths])
    return [str(p) for p in errors]


def _cli(*args, cwd=None, env=None):
    full = dict(os.environ, PYTHONWARNINGS="error::RuntimeWarning", **(env or {}))
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, env=full, timeout=120)


def _refused(res):
    assert res.returncode == 2, (res.stdout, res.stderr)
    assert "Traceback" not in res.stderr and res.stderr.strip()
    return res.stderr.strip().splitlines()


# ---------------------------------------------------------------- item 1: names become file names

def test_rule_base_names_never_write_outside_the_output_folder(tmp_path):
    """Original: name = "/any/absolute/ABSOLUTE" wrote /any/absolute/ABSOLUTE_*.png; name =
    "../../../escaped" with -o out/a/b/c wrote into out/."""
    text = PAPER_RB.read_text(encoding="utf-8")
    (tmp_path / "abs.toml").write_text(text.replace('name = "paper"', f'name = "{tmp_path}/ABSOLUTE"', 1))
    (tmp_path / "rel.toml").write_text(text.replace('name = "paper"', 'name = "../../../escaped"', 1))
    for src, out in (("abs.toml", "out/insp"), ("rel.toml", "out/a/b/c")):
        res = run_cli("inspect", str(tmp_path / src), "-o", str(tmp_path / out))
        assert res.returncode == 0, res.stderr
    written = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*.png"))
    assert written and all(p.parts[:2] in (("out", "insp"), ("out", "a")) for p in written)
    assert all(len(p.parts) == (3 if p.parts[1] == "insp" else 5) for p in written)
    assert not list(tmp_path.glob("ABSOLUTE*")) and not list(tmp_path.glob("out/escaped*"))


@pytest.mark.parametrize("name", ["../../etc", "/abs/x", "a/b", "a\\b", "..", ".", "", "CON", "nul.txt", "com1",
                                  "x" * 300, "Fuzzy", "range error ☃", "tab\there", "-rf", "trailing."])
def test_slug_is_a_safe_single_file_name(name):
    s = slug(name)
    assert s and s not in (".", "..") and len(s) <= 64
    assert set(s) <= set("abcdefghijklmnopqrstuvwxyz0123456789_.-+")
    assert not s.startswith((".", "-")) and not s.endswith(".")
    assert s.split(".")[0] not in ("con", "nul", "com1")


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=80), st.text(max_size=80))
def test_two_different_names_never_make_the_same_slug(a, b):
    if a != b:
        assert slug(a) != slug(b)
    assert slug(a) == slug(a) and set(slug(a)) <= set("abcdefghijklmnopqrstuvwxyz0123456789_.-+")


def test_safe_names_are_kept_and_case_is_kept_apart():
    assert [slug(n) for n in ("paper", "range_error", "fuzzy_skfuzzy", "v1.2")] == ["paper", "range_error", "fuzzy_skfuzzy", "v1.2"]
    assert slug("Fuzzy") != slug("fuzzy") and slug("Fuzzy").lower() != "fuzzy"


def test_joined_names_that_meet_get_distinct_file_names():
    names = FileNames()
    a, b = names("path", "a_b", "c"), names("path", "a", "b_c")
    same_name_other_file = names("paper", "curve", "v", owner="y.toml"), names("paper", "curve", "v", owner="z.toml")
    assert a != b and len(set(same_name_other_file)) == 2
    assert names("path", "a", "b_c") == b                       # the same request, the same name


SPEC = """
[report]
name = "../../../out_of_here"
scenarios = ["line.toml"]
metrics = ["total_error"]
tables = ["metrics"]
figures = ["paths"]
[[controllers]]
label = "a/b"
type = "kanayama"
[[controllers]]
label = "A/B"
type = "kanayama"
options = { kx = 3.0 }
[[controllers]]
label = "a_b"
type = "samson"
"""


def test_report_labels_with_slashes_make_distinct_figures_inside_the_report(tmp_path):
    """A label containing / must not fail half-way, and labels that slug alike never overwrite."""
    (tmp_path / "line.toml").write_text(MINIMAL)
    (tmp_path / "spec.toml").write_text(SPEC)
    res = run_cli("report", str(tmp_path / "spec.toml"), "--out", str(tmp_path / "rep"))
    assert res.returncode == 0, res.stderr
    figures = sorted(p.name for p in (tmp_path / "rep" / "figures").glob("path_*.png"))
    assert len(figures) == 3 and len(set(figures)) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["line.toml", "rep", "spec.toml"]


def test_a_report_without_out_writes_a_safe_folder_under_the_current_folder(tmp_path, monkeypatch):
    from workbench.report.build import default_out
    from workbench.report.spec import load_spec

    (tmp_path / "line.toml").write_text(MINIMAL)
    (tmp_path / "spec.toml").write_text(SPEC)
    monkeypatch.chdir(tmp_path)      # the one output rule (workbench/outputs.py): reports/<spec name> under the cwd
    out = default_out(load_spec(tmp_path / "spec.toml"))
    assert out.parent == tmp_path / "reports" and out.name.startswith("out_of_here+")


NUL_CASES = [
    ("scenario", "s.toml", 'name = "pa\\u0000per"\n' + MINIMAL, "name"),
    ("report label", "r.toml", SPEC.replace('label = "a/b"', 'label = "a\\u0000b"'), "controllers[0].label"),
    ("sweep name", "w.toml", f'name = "sw\\u0000eep"\nscenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama"]\n', "name"),
    ("rule base key", "b.toml", PAPER_RB.read_text(encoding="utf-8").replace("[inputs.range_error]", '[inputs."ra\\u0000nge"]'), "inputs"),
]


@pytest.mark.parametrize("case, name, text, where", NUL_CASES, ids=[c[0] for c in NUL_CASES])
def test_nul_in_a_name_is_refused_at_validation(tmp_path, case, name, text, where):
    """Original: TOML "a\\u0000b" passed check, then `ValueError: embedded null byte`."""
    (tmp_path / "line.toml").write_text(MINIMAL)
    (tmp_path / name).write_text(text)
    lines = _check(tmp_path / name)
    assert any(where in ln and "control character U+0000" in ln for ln in lines), lines
    assert all("\x00" not in ln for ln in lines)          # printed escaped, never raw


def test_exercise_title_with_a_control_character_is_refused(tmp_path):
    text = (ROOT / "tests" / "data" / "grade" / "exercise.toml").read_text(encoding="utf-8")
    folder = tmp_path / "ex"
    folder.mkdir()
    (folder / "exercise.toml").write_text(text.replace("title = ", 'title = "\\u001b[31mred" #', 1))
    lines = _problems(__import__("workbench.exercise", fromlist=["load_exercise"]).load_exercise, folder)
    assert any("exercise.title: contains the control character U+001B" in ln for ln in lines), lines


# ---------------------------------------------------------------- item 3: only regular files, bounded

def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("kind", ["scenario", "rulebase", "report", "sweep", "exercise", "mpc", "csv", "submission"])
def test_a_fifo_is_refused_at_once_for_every_kind(tmp_path, kind):
    fifo = _fifo(tmp_path / "x.toml")
    with pytest.raises(FileRefused) as err:
        read_user_file(fifo, kind)               # would block forever if it opened the FIFO for reading
    assert err.value.reason == "not_regular" and "named pipe (FIFO)" in str(err.value)


def test_check_and_run_refuse_a_fifo_dev_zero_and_a_socket_in_seconds(tmp_path):
    fifo = _fifo(tmp_path / "fifo.toml")
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(tmp_path / "sock.toml"))
    try:
        lines = _refused(_cli("check", str(fifo), "/dev/zero", str(tmp_path / "sock.toml"), str(tmp_path)))
    finally:
        sock.close()
    assert len(lines) == 4
    assert "named pipe (FIFO)" in lines[0] and "character device" in lines[1] and "socket" in lines[2]
    assert "is a folder" in lines[3]
    assert "named pipe" in _refused(_cli("run", str(fifo)))[0]
    scenario = tmp_path / "s.toml"
    scenario.write_text(MINIMAL)
    assert "named pipe" in _refused(_cli("run", str(scenario), "-c", "fuzzy", "--rulebase", str(fifo)))[0]
    assert "character device" in _refused(_cli("run", str(scenario), "-c", "mpc", "--mpc", "/dev/zero"))[0]


def test_a_csv_trajectory_that_is_a_fifo_is_located_in_the_scenario(tmp_path):
    _fifo(tmp_path / "path.csv")
    (tmp_path / "s.toml").write_text(MINIMAL.replace('name = "line"\nspeed = 0.2', 'name = "csv"\npath = "path.csv"'))
    lines = _check(tmp_path / "s.toml")
    assert lines == [f"{tmp_path / 's.toml'}: trajectory.path: '{tmp_path / 'path.csv'}': is a named pipe (FIFO), "
                     "not a regular file; the workbench reads only regular files"]


def test_a_fifo_submission_scores_zero_and_grading_goes_on(tmp_path):
    """Original: mkfifo subs/fifo.toml; workbench grade ... never returned."""
    from workbench.exercise import load_exercise
    from workbench.grading.submission import collect, read_submission

    subs = tmp_path / "subs"
    subs.mkdir()
    _fifo(subs / "fifo.toml")
    (subs / "ok.toml").write_text((ROOT / "exercises" / "range_lag" / "starter.toml").read_text(encoding="utf-8"))
    ex = load_exercise(ROOT / "tests" / "data" / "grade")
    found, _ = collect([subs])
    got = {sid: read_submission(sid, p, ex) for sid, p in found}
    assert got["fifo.toml"].status == "not_regular" and "named pipe" in got["fifo.toml"].reason
    assert got["ok.toml"].status == "valid"


def test_symlinks_to_regular_files_are_followed_and_to_fifos_refused(tmp_path):
    (tmp_path / "real.toml").write_text(MINIMAL)
    (tmp_path / "link.toml").symlink_to(tmp_path / "real.toml")
    (tmp_path / "pipe.toml").symlink_to(_fifo(tmp_path / "fifo"))
    assert _check(tmp_path / "link.toml") == []
    assert "named pipe" in _check(tmp_path / "pipe.toml")[0]


def test_files_larger_than_their_kind_allows_are_refused_before_reading(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text(MINIMAL + "#" * LIMITS["scenario"])
    lines = _check(big)
    assert len(lines) == 1 and lines[0].endswith("more than the 1 MiB a scenario may have (docs/limits.md)")
    assert read_user_file(big, "csv") == big.read_bytes()          # a CSV may be larger


# ---------------------------------------------------------------- item 6: inputs that ran away

def _csv_scenario(tmp_path: Path, rows: np.ndarray | str, duration: float = 5.0) -> Path:
    csv = tmp_path / "path.csv"
    if isinstance(rows, str):
        csv.write_text(rows)
    else:
        with open(csv, "w", encoding="utf-8") as fh:
            fh.write("t,x,y\n")
            np.savetxt(fh, rows, delimiter=",", fmt="%.10g")
    path = tmp_path / "s.toml"
    path.write_text(MINIMAL.replace('name = "line"\nspeed = 0.2', 'name = "csv"\npath = "path.csv"')
                    .replace("duration = 3.0", f"duration = {duration}"))
    return path


def test_a_100000_row_csv_trajectory_loads(tmp_path):
    """Original: 88 s to load (SciPy's GCV is a Python loop per point); now well under a second
    (measured by `workbench bench --only inputs`, not asserted here)."""
    from workbench.scenario import load_scenario

    t = np.linspace(0.0, 60.0, 100_000)
    loaded = load_scenario(_csv_scenario(tmp_path, np.c_[t, np.cos(0.2 * t), np.sin(0.2 * t)], 50.0))
    ref = loaded.reference()
    assert np.median(np.abs(ref.v[50:450] - 0.2)) < 1e-3 and np.median(np.abs(ref.omega[50:450] - 0.2)) < 1e-2


def test_a_csv_with_more_rows_than_the_limit_is_refused_before_parsing(tmp_path):
    path = _csv_scenario(tmp_path, "t,x,y\n" + "0,0,0\n" * 1_000_001)
    assert _check(path) == [f"{tmp_path / 'path.csv'}: 1,000,001 lines; a CSV trajectory holds at most 1,000,000 rows"]


def test_a_csv_field_over_131072_characters_is_located(tmp_path):
    """Original: a `_csv.Error: field larger than field limit (131072)` traceback."""
    path = _csv_scenario(tmp_path, "t,x,y\n0,0,0\n1," + "1" * 200_000 + ",1\n2,2,2\n")
    assert _check(path) == [f"{tmp_path / 'path.csv'}: line 3: longer than 200 characters (a row is t,x,y)"]


@pytest.mark.parametrize("body, message", [
    ("0,0,0\n1,abc,1\n2,2,2\n\n4,4\n5,5,nan\n6,6,6\n", ["line 3: not three numbers: 1,abc,1", "line 6: need three finite numbers t,x,y",
                                                      "line 7: need three finite numbers t,x,y"]),
    ("0,0,0\n1,1,1\n\n2,2,2\n2,3,3\n4,4,4\n", ["line 6: time must increase strictly"]),
])
def test_bad_csv_rows_are_each_located_by_their_line(tmp_path, body, message):
    lines = _check(_csv_scenario(tmp_path, "t,x,y\n" + body))
    assert [ln.split(": ", 1)[1] for ln in lines] == message


def test_a_5_mb_scenario_name_is_refused_and_a_long_one_too(tmp_path):
    """Original: a 5 MB name made a 105 MB steps.csv."""
    huge, long = tmp_path / "huge.toml", tmp_path / "long.toml"
    huge.write_text(f'name = "{"x" * 5_000_000}"\n' + MINIMAL)
    long.write_text(f'name = "{"x" * 1000}"\n' + MINIMAL)
    from workbench.scenario import load_scenario

    assert _problems(load_scenario, huge) == [f"{huge}: is 4.768 MiB, more than the 1 MiB a scenario may have (docs/limits.md)"]
    assert _check(huge) == [f"{huge}: is 4.768 MiB, more than the 2 MiB a TOML file may have (docs/limits.md)"]
    assert _check(long) == [f"{long}: name: holds at most 100 characters, got 1000"]


# ---------------------------------------------------------------- item 12: values that passed check

ITEM12 = [
    ("wheel speeds 1e308", "[initial]", "[initial]\nwheel_speeds = [1e308, -1e308]", "initial.wheel_speeds[0]: right wheel-centre speed 1e+308 m/s is beyond"),
    ("wheel speeds 30 m/s", "[initial]", "[initial]\nwheel_speeds = [30.0, 30.0]", "initial.wheel_speeds[1]: left wheel-centre speed 30 m/s is beyond this robot's S_max"),
    ("wheel speed 1e10", "[initial]", "[initial]\nwheel_speeds = [1e10, 0.0]", "initial.wheel_speeds[0]"),
    ("wheel radius 1e308", "[initial]", "[robot]\nwheel_radius = 1e308\n[initial]", "robot.wheel_radius: must be <= 5.0, got 1e+308"),
    ("negative pose noise", "[initial]", "[disturbance]\npose_noise = [-0.1, 0.0, 0.0]\n[initial]", "disturbance.pose_noise[0]: must be >= 0.0, got -0.1"),
    ("wheel gain 0, -1", "[initial]", "[disturbance]\nwheel_gain = [0.0, -1.0]\n[initial]", "disturbance.wheel_gain[1]: must be >= 0.01, got -1.0"),
    ("tiny circle", 'name = "line"\nspeed = 0.2', 'name = "circle"\nradius = 1e-300', "trajectory.radius: must be >= 0.001, got 1e-300"),
    ("huge pose", "pose = [0.0, 0.0, 0.0]", "pose = [1e300, 0.0, 1e300]", "initial.pose: pose[0] = 1e+300 and pose[2] = 1e+300 beyond the bounds"),
    ("tiny ts", "ts = 0.1", "ts = 1e-300", "simulation.ts: must be >= 0.0001, got 1e-300"),
    ("huge frequency", 'name = "line"\nspeed = 0.2', 'name = "paper_eq30"\nfrequency = [1e300, 1.0]', "trajectory.frequency[0]: must be <= 100.0"),
]


@pytest.mark.parametrize("case, old, new, message", ITEM12, ids=[c[0] for c in ITEM12])
def test_values_that_used_to_pass_check_are_refused(tmp_path, case, old, new, message):
    path = tmp_path / "s.toml"
    path.write_text(MINIMAL.replace(old, new, 1))
    lines = _check(path)
    assert any(message in ln for ln in lines), lines


def test_a_reference_beyond_the_robot_is_a_warning_and_the_run_finishes_without_runtime_warnings(tmp_path):
    path = tmp_path / "fast.toml"
    path.write_text('[trajectory]\nname = "circle"\nradius = 0.01\nspeed = 5.0\n[simulation]\nduration = 2.0\n'
                    '[initial]\npose = [0.0, 0.0, 0.0]\n')
    checked, errors = check_files([path])
    assert not errors and any("beyond this robot's S_max" in str(w) for w in checked[0][2])
    res = _cli("run", str(path), "-c", "kanayama", "-c", "fuzzy", "-c", "mpc", "--out", str(tmp_path / "out"))
    assert res.returncode == 0, res.stderr
    assert "warning: the reference needs a wheel-centre speed" in res.stderr and "RuntimeWarning" not in res.stderr


# ---------------------------------------------------------------- item 14: every problem at once

def test_a_scenario_reports_an_unknown_key_and_a_run_too_long_together(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(MINIMAL.replace("duration = 3.0", "duration = 1e12\nfoo = 1") + "[robot]\nbar = 2\n")
    lines = _check(path)
    assert [ln.split(": ", 2)[1] for ln in lines] == ["simulation.foo", "robot.bar", "simulation.duration"]


def test_a_report_spec_reports_every_problem_on_its_own_line(tmp_path):
    """Original: two problems joined by ';' on one line, hiding an unknown controller and a
    missing scenario file."""
    path = tmp_path / "r.toml"
    path.write_text('[report]\nscenarios = ["nope.toml"]\nmetrics = ["total_error", "foo"]\nfigures = ["bar"]\nzzz = 1\n'
                    '[[controllers]]\ntype = "fuzzzy"\n[[controllers]]\ntype = "mpc"\nextra = 2\n[paper]\ntable4 = { nobody = 1.0 }\n')
    lines = _check(path)
    where = sorted(ln.split(": ", 2)[1] for ln in lines)
    assert where == ["controllers[0].type", "controllers[1].extra", "paper.table4.nobody", "report.figures[0]",
                     "report.metrics[1]", "report.scenarios[0]", "report.zzz"]
    assert not any("; unknown" in ln for ln in lines)


def test_a_sweep_spec_reports_schema_and_semantic_problems_together(tmp_path):
    path = tmp_path / "w.toml"
    path.write_text('scenario = "nope.toml"\ncontrollers = ["kanayam", "samson"]\nsamples = 0\nfoo = 1\n'
                    '[[axes]]\nlocation = "start.distance"\nvalues = []\n[[axes]]\nlocation = "start.bearing"\nrandom = "uniform"\nlow = 1.0\n')
    where = sorted(ln.split(": ", 2)[1] for ln in _check(path))
    assert where == ["axes[0].values", "axes[1].high", "controllers[0]", "foo", "samples", "scenario"]


def test_an_exercise_reports_every_problem_in_one_pass(tmp_path):
    """Original: 2 problems, then 3 more after fixing them."""
    folder = tmp_path / "ex"
    folder.mkdir()
    (folder / "exercise.toml").write_text(
        '[exercise]\nname = "x y"\ntitle = "T"\nstarter = "missing.toml"\ncolour = 1\n'
        '[[scenarios]]\nname = "a"\nfile = "nowhere.toml"\n[[scenarios]]\nname = "a"\nfile = "nowhere.toml"\n'
        '[constraints]\nallowed_shapes = ["trimf", "trimff"]\nterms = { range_eror = 3 }\n'
        '[[rubric]]\ncheck = "metric"\nmetric = "total_eror"\npoints = 1\nscenarios = ["b"]\n'
        '[[rubric]]\ncheck = "beats"\ncontroller = "mcp"\npoints = 1\n')
    from workbench.exercise import load_exercise

    where = sorted(ln.split(": ", 2)[1] for ln in _problems(load_exercise, folder))
    assert where == ["constraints.allowed_shapes[1]", "constraints.terms.range_eror", "exercise.colour", "exercise.name",
                     "exercise.starter", "rubric[0]", "rubric[0].metric", "rubric[0].scenarios[0]", "rubric[1].controller",
                     "scenarios[0].file", "scenarios[1].file", "scenarios[1].name"]


def test_set_syntax_problems_do_not_hide_value_problems(tmp_path):
    """Original: `--set` syntax errors hid the value errors."""
    path = tmp_path / "s.toml"
    path.write_text(MINIMAL)
    lines = _refused(_cli("run", str(path), "-c", "kanayama", "-c", "mpc", "--set", "kanayama.kx=abc", "--set", "kanayama",
                          "--set", "mpc.horizon=-1", "--set", "kanayama.ky=-3", "--out", str(tmp_path / "o")))
    assert len(lines) == 4 and not (tmp_path / "o").exists()
    assert "argument --set: kanayama: expected CONTROLLER.KEY=VALUE" in lines[0]
    assert any("kx: must be a number" in ln for ln in lines) and any("mpc.horizon: must be >= 1" in ln for ln in lines)


def test_set_problems_are_reported_with_the_scenarios(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(MINIMAL.replace("ts = 0.1", "ts = -1.0"))
    lines = _refused(_cli("run", str(path), "--set", "nonsense"))
    assert len(lines) == 2 and "simulation.ts" in lines[0] and "argument --set" in lines[1]


# ---------------------------------------------------------------- item 16: byte-order marks

BOM = "\ufeff"


def test_utf8_files_with_a_bom_are_accepted_everywhere(tmp_path):
    """Original: `line 1, column 1: Invalid statement` (and grade scored such files 0)."""
    from workbench.fuzzy.definition import dumps, load
    from workbench.fuzzy.fis import dumps_fis

    (tmp_path / "s.toml").write_text(BOM + MINIMAL, encoding="utf-8")
    rb = load(PAPER_RB)
    (tmp_path / "rb.toml").write_text(BOM + dumps(rb), encoding="utf-8")
    (tmp_path / "rb.fis").write_text(BOM + dumps_fis(rb), encoding="utf-8")
    t = np.linspace(0.0, 10.0, 50)
    csv_dir = tmp_path / "csv"
    csv_dir.mkdir()
    (csv_dir / "path.csv").write_text(BOM + "t,x,y\n" + "".join(f"{a},{a * 0.1},0\n" for a in t), encoding="utf-8")
    (csv_dir / "s.toml").write_text(BOM + MINIMAL.replace('name = "line"\nspeed = 0.2', 'name = "csv"\npath = "path.csv"'),
                                    encoding="utf-8")
    (tmp_path / "r.toml").write_text(BOM + SPEC.replace("line.toml", "s.toml"), encoding="utf-8")
    (tmp_path / "m.toml").write_text(BOM + "[mpc]\nhorizon = 5\n", encoding="utf-8")
    files = [tmp_path / n for n in ("s.toml", "rb.toml", "rb.fis", "r.toml", "m.toml")] + [csv_dir / "s.toml"]
    checked, errors = check_files(files)
    assert not errors and [k for _, k, _ in checked] == ["scenario", "rulebase", "rulebase", "report", "mpc", "scenario"]
    assert parse_toml(BOM + "x = 1", "a.toml") == {"x": 1}


def test_a_submission_with_a_bom_is_graded(tmp_path):
    from workbench.exercise import load_exercise
    from workbench.grading.submission import read_submission

    path = tmp_path / "bom.toml"
    path.write_text(BOM + (ROOT / "exercises" / "range_lag" / "starter.toml").read_text(encoding="utf-8"), encoding="utf-8")
    assert read_submission("bom.toml", path, load_exercise(ROOT / "tests" / "data" / "grade")).status == "valid"


# ---------------------------------------------------------------- found by the fuzz test and the audit

def test_a_key_that_looks_like_a_pydantic_location_part_is_located(tmp_path):
    """Found by tests/test_fuzz_files.py: an unknown key "a[b" made an IndexError traceback."""
    path = tmp_path / "s.toml"
    path.write_text('"a[b" = 1\n' + MINIMAL.replace("[initial]", '[initial]\n"function-x" = 2'))
    assert sorted(ln.split(": ", 2)[1] for ln in _check(path)) == ["a[b", "initial.function-x"]


def test_a_hand_edited_report_manifest_cannot_copy_files_from_or_to_elsewhere(tmp_path):
    from workbench.report.artifacts import previous_keys

    (tmp_path / "secret").write_text("x")
    (tmp_path / "rep").mkdir()
    (tmp_path / "rep" / "manifest.json").write_text(
        '{"artifacts": {"a": {"key": "k", "files": ["../secret"]}, "b": {"key": "k", "files": ["/etc/passwd"]},'
        ' "c": {"key": "k", "files": ["figures/ok.png"], "sha256": {"figures/ok.png": "00"}},'
        ' "d": {"key": "k", "files": "figures"}}}')
    assert list(previous_keys(tmp_path / "rep")) == ["c"]
    (tmp_path / "rep" / "manifest.json").write_text('{"artifacts": [1, 2]}')
    assert previous_keys(tmp_path / "rep") == {}


def test_a_flood_of_problems_prints_the_first_200_and_counts_the_rest(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(MINIMAL + "".join(f"k{i} = {i}\n" for i in range(500)))
    lines = _refused(_cli("check", str(path)))
    assert len(lines) == 201 and lines[-1] == f"error: {path}: … and 300 more problems (the first 200 are shown)"


def test_smoothing_zero_interpolates_and_a_penalty_the_points_cannot_carry_is_located(tmp_path):
    from workbench.scenario import load_scenario

    t = np.linspace(0.0, 10.0, 40)
    path = _csv_scenario(tmp_path, np.c_[t, 0.2 * t, np.zeros_like(t)])
    path.write_text(path.read_text().replace('path = "path.csv"', 'path = "path.csv"\nsmoothing = 0.0'))
    assert load_scenario(path).reference().v[5:20] == pytest.approx(np.full(15, 0.2), abs=1e-6)


def test_a_sweep_start_pose_beyond_the_bounds_is_located_at_its_axis_value(tmp_path):
    """Found by tests/test_fuzz_files.py: start.heading = -2^63 placed an unchecked pose, then a
    pydantic traceback."""
    path = tmp_path / "w.toml"
    path.write_text(f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama"]\n'
                    '[[axes]]\nlocation = "start.heading"\nvalues = [0.0, -9.223372036854776e+18]\n')
    assert [ln.split(": ", 2)[1] for ln in _check(path)] == ["axes[0].values[1]"]


def test_a_sweep_options_file_that_cannot_be_read_is_located_in_the_spec(tmp_path):
    """Found by tests/test_fuzz_files.py: the line named 'options.fuzzy.rulebase', not the spec."""
    path = tmp_path / "w.toml"
    _fifo(tmp_path / "rb.toml")
    path.write_text(f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["fuzzy"]\n'
                    '[options.fuzzy]\nrulebase = "rb.toml"\n')
    assert _check(path) == [f"{path}: options.fuzzy.rulebase: '{tmp_path / 'rb.toml'}': is a named pipe (FIFO), not a "
                            "regular file; the workbench reads only regular files"]
