"""The paper report tells the whole truth: tests that read the report `workbench report` builds
with no arguments, run from a folder outside the repository (issue 11; issue 10 item 17)."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import ROOT, run_cli
from workbench.report.audit import read_audit

UNIT = re.compile(r"\[[^\]]+\]")


def _tree(folder: Path) -> set[str]:
    """Every file under ``folder`` (a report written there would add some)."""
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """`workbench report` with no arguments, from an empty folder outside the repository."""
    import workbench

    package = Path(workbench.__file__).resolve().parent
    before = _tree(package)
    cwd = tmp_path_factory.mktemp("elsewhere")
    res = run_cli("report", cwd=cwd)
    assert res.returncode == 0, res.stderr[-3000:]
    assert _tree(package) == before                                   # nothing written inside the package
    out = cwd / "reports" / "paper"
    assert f"report: {out.resolve() / 'report.html'}" in res.stdout     # says where, absolutely
    assert sorted(p.name for p in cwd.iterdir()) == ["reports"]        # and nothing else under the cwd
    return out


def _section(md: str, title: str) -> str:
    start = md.index(f"## {title}")
    end = md.find("\n## ", start + 3)
    return md[start:end if end > 0 else None]


def _tables(md: str) -> list[list[dict[str, str]]]:
    """Every Markdown table of ``md`` as rows of {header: cell}."""
    out, block = [], []
    for line in md.splitlines() + [""]:
        if line.startswith("|"):
            block.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif block:
            head, rows = block[0], block[2:]
            out.append([dict(zip(head, r)) for r in rows])
            block = []
    return out


def test_contents_links_resolve_and_cusps_lie_within_the_run(built):
    html = (built / "report.html").read_text(encoding="utf-8")
    ids = set(re.findall(r'id="([^"]+)"', html))
    links = re.findall(r'href="#([^"]+)"', html)
    assert len(links) >= 10 and [h for h in links if h not in ids] == []
    cusps = re.search(r"cusps \(reference speed 0\) at t = ([\d., ]+) s", html).group(1)
    assert [float(t) for t in cusps.split(",")] == pytest.approx([7.5, 22.5], abs=0.05)   # Eq. 30: 2π/0.4189 · (1/4, 3/4)


def test_every_fuzzy_label_names_its_engine(built):
    md = (built / "report.md").read_text(encoding="utf-8")
    runs = pd.read_csv(built / "runs.csv")
    fuzzy = runs[runs["controller_type"] == "fuzzy"]
    assert set(fuzzy["param_engine"]) == {"fast", "skfuzzy"}
    for label, engine in zip(fuzzy["controller"], fuzzy["param_engine"]):   # CSV labels
        assert engine in label
    engines = ("(lookup table)", "(scikit-fuzzy)")
    cells = [v for table in _tables(md) for row in table for k, v in row.items() if k in ("controller", "shown as", "lowest")]
    fuzzy_cells = [c for c in cells if "fuzzy" in c]
    assert fuzzy_cells and all(any(e in part for e in engines) for c in fuzzy_cells for part in c.split(" = ") if "fuzzy" in part)
    for csv in (built / "tables").glob("*.csv"):
        table = pd.read_csv(csv)
        if "controller" in table and not csv.name.startswith("start_poses"):
            assert all(any(e in c for e in engines) for c in table["controller"] if "fuzzy" in c), csv.name
    legends = [t for png in (built / "figures").glob("*.png") for a in read_audit(png)["axes"] for t in a["legend"]]
    assert any("fuzzy" in t for t in legends)
    assert all(any(e in t for e in engines) for t in legends if t.startswith("fuzzy")), legends
    timing = [b for b in _section(md, "Summary: what the data supports").splitlines() if "Processing time" in b]
    assert len(timing) == 1 and all(f"fuzzy {e}" in timing[0] for e in engines)   # the timing stated for both engines


def test_approach_and_tracking_add_up_to_the_total_and_match_the_steps(built):
    split = pd.read_csv(built / "tables" / "approach_tracking.csv")
    steps = pd.read_csv(built / "steps.csv")
    runs = pd.read_csv(built / "runs.csv")
    approach = [c for c in split.columns if c.startswith("approach t <")][0]
    tracking = [c for c in split.columns if c.startswith("tracking t ≥")][0]
    t_a = float(re.search(r"< ([\d.]+) s", approach).group(1))
    assert len(split) == len(runs) == 16   # 8 controllers (with samson and lqr, issue 14) x 2 scenarios
    assert (split[approach] + split[tracking]).to_numpy() == pytest.approx(split["total_error [m]"].to_numpy(), rel=1e-7)
    shown = {"fuzzy_fast": "fuzzy (lookup table)", "fuzzy_skfuzzy": "fuzzy (scikit-fuzzy)"}
    for (scn, label), run in steps.groupby(["scenario", "controller"]):   # independent: the raw steps
        row = split[(split["scenario"] == scn) & (split["controller"] == shown.get(label, label))].iloc[0]
        assert row[approach] == pytest.approx(run.loc[run["t"] < t_a, "range_error"].sum(), rel=1e-7)
        assert row[tracking] == pytest.approx(run.loc[run["t"] >= t_a, "range_error"].sum(), rel=1e-7)
    t4 = pd.read_csv(built / "tables" / "paper_table4.csv")
    assert (t4[approach] + t4[tracking]).to_numpy() == pytest.approx(t4["workbench_total_error_m"].to_numpy(), rel=1e-7)


def test_summary_sentences_about_the_paper_carry_their_conditions_and_the_data(built):
    md = (built / "report.md").read_text(encoding="utf-8")
    bullets = [b for b in _section(md, "Summary: what the data supports").splitlines() if b.startswith("- ")]
    about_paper = [b for b in bullets if "paper" in b.lower()]
    assert len(about_paper) >= 6
    for b in about_paper:
        if b.startswith("- **Tuning effort"):
            continue                                                   # the tuning statement is the condition itself
        cond = b.split("*Conditions:*", 1)
        assert len(cond) == 2, b
        assert "start" in cond[1] and ("engine" in cond[1]) and "tuning" in cond[1], b
    runs = pd.read_csv(built / "runs.csv").set_index(["scenario", "controller"])
    first = next(b for b in bullets if b.startswith("- **Total error**") and "`paper`" in b)
    for label in ("fuzzy_fast", "mpc"):                                # the numbers are this build's
        assert f"{runs.loc[('paper', label), 'total_error']:.4g}" in first
    x0, y0 = runs.loc[("paper", "mpc"), "x0"], runs.loc[("paper", "mpc"), "y0"]
    assert f"({x0:g} m, {y0:g} m," in first
    assert "NOT the same" in next(b for b in bullets if b.startswith("- **Tuning effort"))
    where = next(b for b in bullets if "is reproduced:**" in b)
    study = pd.read_csv(built / "tables" / "start_poses_paper.csv")
    wide = study.pivot_table(index=["distance_m", "bearing_deg", "heading_deg"], columns="controller", values="total_error")
    k = int((wide["fuzzy_fast"] < wide["mpc"]).sum())
    assert f"at {k} of {len(wide)} start poses" in where                # recomputed from the study's own table


def test_variants_and_literal_kanayama_are_reported_with_their_numbers(built):
    md = (built / "report.md").read_text(encoding="utf-8")
    runs = pd.read_csv(built / "runs.csv").set_index(["scenario", "controller"])
    lit = f"{runs.loc[('paper', 'kanayama_literal'), 'total_error']:.4g}"
    assert lit in _section(md, "Paper versus workbench") and "|v_r|" in md
    eq19 = next(b for b in md.splitlines() if b.startswith("- **Variant mpc_eq19**"))
    assert f"{runs.loc[('paper', 'mpc_eq19'), 'total_error']:.4g}" in eq19
    assert f"{runs.loc[('figure8', 'mpc_eq19'), 'total_error']:.4g}" in eq19


def test_no_figure_has_an_axis_without_a_unit_nor_a_layout_problem(built):
    pngs = sorted((built / "figures").glob("*.png"))
    assert len(pngs) >= 40
    for png in pngs:
        audit = read_audit(png)
        assert audit, f"{png.name} has no audit"
        assert audit["problems"] == [], (png.name, audit["problems"])
        assert audit["width_px"] >= 1200 and audit["dpi"] >= 200, png.name
        assert png.with_suffix(".svg").is_file(), png.name
        for ax in audit["axes"]:
            if not ax.get("axis_on", True):
                continue                     # a table drawn on an axes with its axis switched off: no scale to label
            labels = [ax["ylabel"]] if ax["colorbar"] else [ax["xlabel"], ax["ylabel"]]
            for label in labels:
                if ax["colorbar"] and not label:
                    continue
                assert UNIT.search(label), f"{png.name}: axis '{label}' has no unit"


def test_frozen_time_fuzzy_stability_says_in_the_figure_what_it_is_not(built):
    md = (built / "report.md").read_text(encoding="utf-8")
    frozen = read_audit(built / "figures" / "stability_fuzzy_fast_paper.png")
    assert any("NOT a stability verdict" in t for t in frozen["texts"])
    assert (built / "figures" / "stability_run_fuzzy_fast_paper.png").is_file()
    rows = [r for t in _tables(_section(md, "Stability along the reference")) for r in t if "fuzzy" in r.get("controller", "")]
    assert rows and all(r.get("max ρ", "not meaningful") == "not meaningful" for r in rows if "max ρ" in r)


def test_the_printed_command_reproduces_a_run(built, tmp_path):
    md = (built / "report.md").read_text(encoding="utf-8")
    row = next(r for t in _tables(_section(md, "Runs")) for r in t if r.get("label (CSV)") == "`mpc_eq19`"
               and r["scenario"] == "paper")
    cmd = shlex.split(row["reproduce with"].strip("`"))
    assert cmd[:2] == ["workbench", "run"]
    res = run_cli(*cmd[1:], "--out", str(tmp_path / "again"), cwd=built.parent.parent)
    assert res.returncode == 0, res.stderr
    again = pd.read_csv(tmp_path / "again" / "runs.csv")["total_error"].item()
    runs = pd.read_csv(built / "runs.csv").set_index(["scenario", "controller"])
    assert again == pytest.approx(runs.loc[("paper", "mpc_eq19"), "total_error"], rel=1e-9)


def _readme_examples() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = text.split("Examples, from the repository's folder", 1)[1].split("```sh\n", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line.strip() and not line.startswith("#")]


def test_readme_commands_run_as_written(built, tmp_path):
    for folder in ("scenarios", "rulebases", "settings", "reports", "examples"):
        shutil.copytree(ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns("paper"))
    shutil.copytree(built, tmp_path / "reports" / "paper")
    lines = _readme_examples()
    assert any("--controller mpc kanayama" in line for line in lines)      # several names after one option
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    for line in lines:
        argv = shlex.split(line)
        argv = ([sys.executable, "-m", "workbench", *argv[1:]] if argv[0] == "workbench"
                else [sys.executable, *argv[1:]] if argv[0] == "python" else argv)
        res = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, env=env, timeout=600)
        assert res.returncode == 0, f"{line}\n{res.stderr[-2000:]}"
    assert (tmp_path / "runs" / "paper" / "runs.csv").is_file()
    assert set(pd.read_csv(tmp_path / "runs" / "paper" / "runs.csv")["controller"]) == {"mpc", "kanayama"}
    assert (tmp_path / "runs" / "examples" / "analyse_report" / "position_error.png").is_file()
    assert not (tmp_path / "reports" / "paper" / "examples_position_error.png").exists()


def test_html_report_at_desktop_and_phone_width(built, tmp_path):
    chromium = shutil.which("chromium")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    if chromium is None or sync_playwright is None:
        if os.environ.get("CI"):
            pytest.fail("CI must run the browser test: chromium or playwright is missing (.ci/run installs them)")
        pytest.skip("chromium or playwright not installed")
    shots = Path(os.environ.get("WORKBENCH_SCREENSHOTS", tmp_path))
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run"])
        for width in (1400, 400):
            page = browser.new_page(viewport={"width": width, "height": 900})
            page.goto((built / "report.html").as_uri())
            loaded = page.evaluate("Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)")
            inside = page.evaluate("""() => Array.from(document.images).every(i => i.getBoundingClientRect().right <= window.innerWidth + 1)""")
            wide = page.evaluate("""() => Array.from(document.body.querySelectorAll('body > *'))
                .filter(e => e.tagName !== 'TABLE' && e.scrollWidth > window.innerWidth + 1).map(e => e.tagName)""")
            scroll = page.evaluate("document.documentElement.scrollWidth - window.innerWidth")
            page.screenshot(path=str(shots / f"report_{width}.png"), full_page=False)
            assert len(loaded) >= 40 and all(loaded), width
            assert inside, width
            assert wide == [] and scroll <= 1, (width, wide, scroll)
            page.close()
        browser.close()
