"""Controller plug-ins (issue 14 item 5): the example package ``examples/my_controller`` is
pip-installed (into a folder of its own, put on the path: the shared environment is not touched)
and its entry point ``bounded`` runs where a built-in runs: ``run``, ``report``, ``sweep``,
``stability`` and ``grade``; ``package.module:factory`` names work too; broken plug-ins are one
located line and exit status 2, never a traceback.

Independent truth: with a saturation distance far beyond any error (e_max = 1e6 m) the bounded
law is Kanayama's law (tanh(x/E)·E = x to 1e-13 for |x| < 1), so its run must equal the built-in
``kanayama`` run to 1e-9."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "my_controller"

SHORT = """
[trajectory]
name = "figure8"
period = 30.0
[simulation]
ts = 0.1
duration = 4.0
[initial]
pose = [1.1, 0.8, 0.0]
"""


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """``pip install examples/my_controller`` into a private folder (its dependencies are the
    workbench itself and pydantic, already there)."""
    import shutil

    target = tmp_path_factory.mktemp("plugin-site")
    source = tmp_path_factory.mktemp("plugin-src") / "my_controller"   # a copy: the build leaves build/ behind
    shutil.copytree(EXAMPLE, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(source)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    assert list(target.glob("wmr_my_controller-*.dist-info/entry_points.txt"))
    return target


def wb(*args: str, site: Path | None = None, cwd: Path | None = None, path: str = "") -> subprocess.CompletedProcess[str]:
    extra = [str(site)] if site is not None else []
    env = dict(os.environ, PYTHONWARNINGS="ignore", MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([*extra, *([path] if path else []), str(ROOT)]))
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True, text=True, cwd=cwd or ROOT,
                          env=env, timeout=900)


def test_entry_point_runs_and_equals_kanayama_when_it_never_saturates(site, tmp_path):
    scn = tmp_path / "s.toml"
    scn.write_text(SHORT, encoding="utf-8")
    r = wb("run", str(scn), "-c", "bounded", "kanayama", "--set", "bounded.e_max=1e6", "--out", str(tmp_path / "o"), site=site)
    assert r.returncode == 0, r.stderr
    steps = pd.read_csv(tmp_path / "o" / "steps.csv")
    ours, theirs = (steps[steps.controller == c].reset_index(drop=True) for c in ("bounded", "kanayama"))
    for col in ("x", "y", "theta", "v", "omega"):
        assert (ours[col] - theirs[col]).abs().max() < 1e-9, col
    runs = pd.read_csv(tmp_path / "o" / "runs.csv")
    assert "param_e_max" in runs.columns or "e_max" in " ".join(runs.columns)


def test_the_entry_point_is_listed_and_bad_options_are_located(site, tmp_path):
    scn = tmp_path / "s.toml"
    scn.write_text(SHORT, encoding="utf-8")
    r = wb("run", str(scn), "-c", "bounded", "--set", "bounded.kx=-1", "--out", str(tmp_path / "o"), site=site)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "error: options of controller 'bounded': kx:" in r.stderr
    r = wb("run", str(scn), "-c", "bounde", "--out", str(tmp_path / "o"), site=site)
    assert r.returncode == 2 and "did you mean 'bounded'" in r.stderr and "Traceback" not in r.stderr


def test_entry_point_runs_in_a_report_and_in_grade(site, tmp_path):
    (tmp_path / "s.toml").write_text(SHORT, encoding="utf-8")
    (tmp_path / "r.toml").write_text("""
[report]
name = "plug"
scenarios = ["s.toml"]
tables = ["metrics"]
figures = ["paths"]
[[controllers]]
type = "bounded"
[controllers.options]
e_max = 0.05
[[controllers]]
type = "kanayama"
""", encoding="utf-8")
    r = wb("report", "r.toml", site=site, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    runs = pd.read_csv(tmp_path / "reports" / "plug" / "runs.csv")
    assert set(runs.controller) == {"bounded", "kanayama"} and set(runs.status) == {"ok"}

    ex = tmp_path / "ex"
    ex.mkdir()
    (ex / "s.toml").write_text(SHORT, encoding="utf-8")
    (ex / "starter.toml").write_bytes((ROOT / "rulebases" / "paper.toml").read_bytes())
    (ex / "exercise.toml").write_text("""
[exercise]
name = "beat_bounded"
title = "Beat the bounded plug-in"
[[scenarios]]
name = "f8"
file = "s.toml"
[[rubric]]
check = "validates"
points = 10
[[rubric]]
check = "beats"
controller = "bounded"
metric = "total_error"
scenarios = ["f8"]
points = 90
""", encoding="utf-8")
    r = wb("grade", str(ex / "exercise.toml"), str(ROOT / "rulebases" / "paper.toml"), "--out", str(tmp_path / "g"),
           site=site)
    assert r.returncode in (0, 1), r.stderr[-3000:]
    assert "Traceback" not in r.stderr
    graded = "\n".join(p.read_text(encoding="utf-8", errors="replace") for p in (tmp_path / "g").rglob("*") if p.is_file())
    assert "bounded" in graded


def test_module_factory_name_runs_in_sweep_and_stability_without_installing(tmp_path):
    (tmp_path / "s.toml").write_text(SHORT, encoding="utf-8")
    r = wb("stability", str(tmp_path / "s.toml"), "-c", "my_controller:make", "kanayama", "--set",
           "my_controller:make.e_max=1e6", "--out", str(tmp_path / "st"), path=str(EXAMPLE))
    assert r.returncode == 0, r.stderr[-3000:]
    ours = pd.read_csv(next((tmp_path / "st").glob("stability_my_controller_make*.csv")))
    theirs = pd.read_csv(next((tmp_path / "st").glob("stability_kanayama*.csv")))
    # the same law at zero error: the same frozen-time gains and spectral radii (finite differences)
    assert (ours.spectral_radius - theirs.spectral_radius).abs().max() < 1e-6
    assert (ours.k21 - theirs.k21).abs().max() < 1e-4 * theirs.k21.abs().max()
    (tmp_path / "sw.toml").write_text("""
name = "plug"
scenario = "s.toml"
controllers = ["my_controller:make", "kanayama"]
[[axes]]
location = "controllers.my_controller:make.e_max"
values = [0.05, 1e6]
""", encoding="utf-8")
    r = wb("sweep", str(tmp_path / "sw.toml"), "--out", str(tmp_path / "swo"), path=str(EXAMPLE))
    assert r.returncode == 0, r.stderr[-3000:]
    runs = pd.concat([pd.read_csv(p) if p.suffix == ".csv" else pd.read_parquet(p)
                      for p in (tmp_path / "swo").rglob("runs.*") if p.suffix in (".csv", ".parquet")])
    ok = runs[runs.status == "ok"]
    assert set(ok.controller) == {"my_controller:make", "kanayama"}, runs[["controller", "status", "error"]]
    kan = ok[ok.controller == "kanayama"].total_error.iloc[0]
    assert sorted(ok[ok.controller == "my_controller:make"].total_error)[0] == pytest.approx(kan, rel=1e-9)


BROKEN = {
    "import_fails.py": ("raise RuntimeError('boom at import')\n", "import_fails:make", "importing import_fails failed: RuntimeError: boom at import"),
    "no_attr.py": ("x = 1\n", "no_attr:make", "has no attribute 'make'"),
    "not_callable.py": ("make = 42\n", "not_callable:make", "neither a ControllerType nor a factory"),
    "factory_raises.py": ("def make(ctx):\n    raise ValueError('bad gains')\n", "factory_raises:make", "its factory failed: ValueError: bad gains"),
    "wrong_object.py": ("def make(ctx):\n    return object()\n", "wrong_object:make", "without name, params, diagnostic_names, diagnostics, reset, step"),
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_a_broken_plugin_is_one_located_line_and_exit_2(name, tmp_path):
    text, target, message = BROKEN[name]
    (tmp_path / name).write_text(text, encoding="utf-8")
    (tmp_path / "s.toml").write_text(SHORT, encoding="utf-8")
    r = wb("run", str(tmp_path / "s.toml"), "-c", target, "--out", str(tmp_path / "o"), path=str(tmp_path))
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and message in r.stderr, r.stderr
    assert r.stderr.startswith("error: argument --controller: controller") or r.stderr.startswith("error: options of controller")


def test_a_plugin_whose_step_raises_fails_the_run_with_its_reason(tmp_path):
    (tmp_path / "step_raises.py").write_text("""
class C:
    name = "c"; params = {}; diagnostic_names = (); diagnostics = {}
    def reset(self): pass
    def step(self, t, state, ref):
        raise ZeroDivisionError("divided by the lateral error")
def make(ctx):
    return C()
""", encoding="utf-8")
    (tmp_path / "s.toml").write_text(SHORT, encoding="utf-8")
    r = wb("run", str(tmp_path / "s.toml"), "-c", "step_raises:make", "--out", str(tmp_path / "o"), path=str(tmp_path))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "controller 'step_raises:make' failed at t = 0 s: ZeroDivisionError: divided by the lateral error" in r.stderr
