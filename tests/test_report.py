"""``workbench report``: every table and figure, reuse of unchanged runs, bad specs, atomic replacement."""

import json
import re
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from tests.conftest import ROOT, run_cli
from workbench.errors import InputError
from workbench.report.build import build_report

SPEC = """
[report]
name = "small"
title = "Small comparison"
scenarios = ["paper.toml", "line.toml"]
figures = ["paths", "compute_time", "commands", "errors"]
[[controllers]]
type = "kanayama"
[[controllers]]
type = "samson"
[paper]
table4 = {{ kanayama = 27.02, samson = 37.50 }}
processing_time_s = {{ kanayama = 0.015, samson = 0.3 }}
"""

LINE = """
[trajectory]
name = "line"
speed = 0.2
[simulation]
ts = 0.1
duration = {duration}
[initial]
pose = [0.0, -0.2, 0.0]
"""


def _make_spec(folder):
    shutil.copy(ROOT / "scenarios" / "paper.toml", folder / "paper.toml")
    (folder / "line.toml").write_text(LINE.format(duration=5.0))
    path = folder / "small.toml"
    path.write_text(SPEC.format())
    return path


@pytest.fixture
def spec(tmp_path):
    return _make_spec(tmp_path)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """One report built once for the tests that only need a previous report to exist."""
    folder = tmp_path_factory.mktemp("built")
    out = folder / "rep"
    build_report(_make_spec(folder), out)
    return out


def _previous(built, tmp_path):
    out = tmp_path / "rep"
    shutil.copytree(built, out)
    return out


def test_report_writes_csvs_tables_figures_markdown_html_and_manifest(spec, tmp_path):
    out = tmp_path / "rep"
    outcome = build_report(spec, out)
    names = set(outcome.files)
    assert {"steps.csv", "runs.csv", "report.md", "report.html", "manifest.json",
            "tables/paper_table4.csv", "tables/metrics.csv", "tables/timing.csv"} <= names
    for scn in ("paper", "line"):
        figs = [f"errors_{scn}", f"compute_time_{scn}"] + [f"{k}_{scn}_{c}" for k in ("path", "commands") for c in ("kanayama", "samson")]
        for fig in figs:
            assert f"figures/{fig}.png" in names and f"figures/{fig}.svg" in names
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 4 and set(runs["controller"]) == {"kanayama", "samson"}
    t4 = pd.read_csv(out / "tables" / "paper_table4.csv")
    ours = runs[(runs.scenario == "paper") & (runs.controller == "kanayama")]["total_error"].item()
    assert t4.set_index("controller").loc["kanayama", "workbench_total_error_m"] == pytest.approx(ours)
    assert t4.set_index("controller").loc["kanayama", "paper_error_quantity"] == 27.02
    md = (out / "report.md").read_text()
    for heading in ("Table 4", "All metrics", "Processing time", "Paper versus workbench", "Runs"):
        assert f"## {heading}" in md
    html = (out / "report.html").read_text()
    assert html.count('src="data:image/png;base64,') == 12
    assert not re.search(r'src="(?!data:)', html)                 # nothing to fetch: opens from disk
    manifest = json.loads((out / "manifest.json").read_text())
    assert set(manifest["inputs"]) == {str(spec), str((spec.parent / "paper.toml").resolve()), str((spec.parent / "line.toml").resolve())}
    assert manifest["versions"]["scikit-fuzzy"] == "0.5.0" and manifest["seed"] == 0


def test_rerun_reuses_unchanged_runs_and_recomputes_changed_ones(spec, tmp_path):
    out = tmp_path / "rep"
    first = build_report(spec, out)
    assert len(first.computed) == 4 and not first.reused
    again = build_report(spec, out)
    assert not again.computed and len(again.reused) == 4
    (spec.parent / "line.toml").write_text(LINE.format(duration=6.0))   # edit one input
    third = build_report(spec, out)
    assert sorted(third.computed) == ["kanayama@line", "samson@line"]
    assert sorted(third.reused) == ["kanayama@paper", "samson@paper"]
    md = (out / "report.md").read_text()
    assert md.count("reused from the previous report") == 2
    manifest = json.loads((out / "manifest.json").read_text())
    assert "path_paper_kanayama" in manifest["artifacts_reused"]          # figures of unchanged runs are copied
    assert "path_line_kanayama" not in manifest["artifacts_reused"]
    steps = pd.read_csv(out / "steps.csv")
    assert steps[steps.scenario == "line"].groupby("controller")["t"].max().tolist() == [6.0, 6.0]


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.replace('"line.toml"]', '"nope.toml"]'), r"report\.scenarios\[1\]: scenario file not found: nope\.toml"),
    (lambda s: s.replace('type = "samson"', 'type = "samsun"'), r"controllers\[1\]\.type: unknown controller 'samsun' \(did you mean 'samson'\?\)"),
    (lambda s: s.replace('figures = [', 'metrics = ["total_eror"]\nfigures = ['), r"report\.metrics\[0\]: unknown metric 'total_eror' \(did you mean 'total_error'\?\)"),
    (lambda s: s.replace('type = "samson"', 'type = "fuzzy"\nrulebase = "missing.toml"'), r"controllers\[1\]\.rulebase: file not found: missing\.toml"),
    (lambda s: "", r"report: required key is missing"),
    (lambda s: s.replace("table4 = { kanayama", "table4 = { kanayma"), r"paper\.table4\.kanayma: unknown controller label 'kanayma' \(did you mean 'kanayama'\?\)"),
    (lambda s: s + 'scenario = "papr"\n', r"paper\.scenario: unknown scenario 'papr' \(did you mean 'paper'\?\)"),
])
def test_bad_spec_is_located_and_leaves_the_previous_report_intact(spec, built, tmp_path, edit, message):
    out = _previous(built, tmp_path)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    spec.write_text(edit(spec.read_text()))
    res = run_cli("report", str(spec), "--out", str(out))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert re.search(message, res.stderr), res.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_output_folder_that_cannot_be_written(spec, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(InputError, match="exists and is not a folder"):
        build_report(spec, blocker / "rep")


def test_a_run_failing_midway_keeps_the_previous_report(spec, built, tmp_path, monkeypatch):
    out = _previous(built, tmp_path)
    before = (out / "report.html").read_bytes()
    (spec.parent / "line.toml").write_text(LINE.format(duration=7.0))
    import workbench.report.runs as runs_mod
    from workbench.errors import SimulationError

    def broken(loaded, controller, reference=None):
        raise SimulationError("non-finite command at step 12")

    monkeypatch.setattr(runs_mod, "simulate", broken)
    with pytest.raises(SimulationError):
        build_report(spec, out)
    assert (out / "report.html").read_bytes() == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".rep")] == []


def test_example_script_reproduces_the_report_table(built, tmp_path):
    out = _previous(built, tmp_path)
    res = subprocess.run([sys.executable, str(ROOT / "examples" / "analyse_report.py"), str(out), "--out", str(tmp_path / "ex")],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 0, res.stderr
    runs = pd.read_csv(out / "runs.csv")
    value = runs[(runs.scenario == "line") & (runs.controller == "samson")]["total_error"].item()
    assert f"{value:.4g}" in res.stdout
    assert (tmp_path / "ex" / "position_error.png").stat().st_size > 10_000   # its own folder, not the report's


def test_html_report_renders_in_headless_chromium(built, tmp_path):
    import os

    chromium = shutil.which("chromium")
    if chromium is None and os.environ.get("CI"):
        pytest.fail("CI must run the browser test: chromium is missing (.ci/run installs it)")
    playwright = pytest.importorskip("playwright.sync_api")
    if chromium is None:
        pytest.skip("chromium not installed")
    out = _previous(built, tmp_path)
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run"])
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto((out / "report.html").as_uri())
        loaded = page.evaluate("Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)")
        text = page.inner_text("body")
        page.screenshot(path=str(out / "screenshot.png"), full_page=False)
        browser.close()
    assert len(loaded) == 12 and all(loaded)
    assert "Paper versus workbench" in text and len(text) > 2000
    from PIL import Image

    img = Image.open(out / "screenshot.png").convert("L")
    lo, hi = img.getextrema()
    assert hi - lo > 100                                          # not a blank page


def test_fuzzy_without_a_rulebase_key_is_keyed_on_the_default_rule_base(tmp_path, monkeypatch):
    """A spec that leaves out `rulebase` uses rulebases/paper.toml; editing that file recomputes the run."""
    (tmp_path / "rulebases").mkdir()
    rb = tmp_path / "rulebases" / "paper.toml"
    rb.write_text((ROOT / "rulebases" / "paper.toml").read_text())
    (tmp_path / "line.toml").write_text(LINE.format(duration=3.0))
    (tmp_path / "spec.toml").write_text('[report]\nscenarios = ["line.toml"]\nfigures = ["errors"]\ntables = ["metrics"]\n'
                                        '[[controllers]]\ntype = "fuzzy"\n')
    monkeypatch.chdir(tmp_path)
    first = build_report(tmp_path / "spec.toml", tmp_path / "rep")
    assert first.computed == ["fuzzy@line"]
    assert str(rb.resolve()) in json.loads((tmp_path / "rep" / "manifest.json").read_text())["inputs"]
    assert build_report(tmp_path / "spec.toml", tmp_path / "rep").reused == ["fuzzy@line"]
    rb.write_text(rb.read_text().replace("params = [0.0, 0.0, 0.01]", "params = [0.0, 0.0, 0.02]", 1))
    assert build_report(tmp_path / "spec.toml", tmp_path / "rep").computed == ["fuzzy@line"]
