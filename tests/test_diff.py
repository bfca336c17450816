"""``workbench diff``: a changed term and a changed rule are found, control surfaces compared,
identical rule bases say so, and the figures and pages are written."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import run_cli
from workbench.fuzzy.definition import load, loads
from workbench.grading.diff import diff_markdown, diff_rulebases

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "rulebases" / "paper.toml"


def _changed() -> str:
    text = PAPER.read_text(encoding="utf-8")
    text = text.replace('terms.Z = { shape = "trimf", params = [0.0, 0.0, 0.01] }',
                        'terms.Z = { shape = "trimf", params = [0.0, 0.0, 0.015] }')
    return text.replace('if = { range_error = "M" }\nthen = { v = "M" }', 'if = { range_error = "M" }\nthen = { v = "F" }')


def test_diff_finds_changed_term_and_rule():
    d = diff_rulebases(load(PAPER), loads(_changed(), "b.toml"), ("paper", "mine"))
    changed = [v for v in d.variables if v.status == "changed"]
    assert [(v.kind, v.name, v.changed_terms) for v in changed] == [("input", "range_error", {"Z"})]
    assert changed[0].changes == ["term Z: trimf [0, 0, 0.01] → trimf [0, 0, 0.015]"]
    assert [(r.status, r.text_a, r.text_b) for r in d.rules] == [
        ("changed", "if range_error is M then v is M", "if range_error is M then v is F")]
    surfaces = {s["output"]: s["max_abs"] for s in d.surfaces}
    # By hand: at range_error = 0.035 only M fires (N and F end and start there), so v is the centroid
    # of the consequent: M's symmetric triangle [0.15, 0.25, 0.35] → 0.25, F's [0.25, 0.35, 0.45] →
    # 0.35. The change of Z moves v by less (Z and VN conclude 0 and 0.05 m/s). ω is untouched.
    assert surfaces["omega"] == 0.0 and surfaces["v"] == pytest.approx(0.1, abs=1e-9)
    md = diff_markdown(d)
    assert "changed: if range_error is M then v is M → now v is F" in md
    assert "largest |mine − paper|" in md


def test_identical_rule_bases_are_the_same():
    d = diff_rulebases(load(PAPER), load(PAPER))
    assert d.same and "define the same controller" in diff_markdown(d)


def test_added_and_removed_terms_and_rules(tmp_path):
    a = load(ROOT / "exercises/slow_in_turns/starter.toml")
    b = load(ROOT / "exercises/slow_in_turns/teacher/solution.toml")
    d = diff_rulebases(a, b)
    statuses = {r.status for r in d.rules}
    assert statuses == {"added", "removed"}
    (v,) = [s for s in d.surfaces if s["output"] == "v"]
    # By hand: where range_error is VF and heading_error NB (or PB) at their peaks, the starter says
    # v is VF (trimf [0.35, 0.5, 0.5], centroid (a + b + c)/3 = 0.45) and the solution v is Z
    # ([0, 0, 0.1], centroid 1/30): a difference of 0.45 − 1/30 = 5/12 m/s.
    assert v["inputs"] == ("range_error", "heading_error") and v["max_abs"] == pytest.approx(5 / 12, abs=1e-6)


def test_cli_diff_prints_and_writes(tmp_path):
    (tmp_path / "mine.toml").write_text(_changed(), encoding="utf-8")
    r = run_cli("diff", str(PAPER), str(tmp_path / "mine.toml"), "--out", str(tmp_path / "d"))
    assert r.returncode == 0, r.stderr
    assert "term Z: trimf [0, 0, 0.01] → trimf [0, 0, 0.015]" in r.stdout
    names = sorted(p.name for p in (tmp_path / "d").iterdir())
    assert names == ["diff.html", "diff.md", "mf_input_range_error.png", "surface_v.png"]


def test_cli_diff_bad_file_exit_2(tmp_path):
    (tmp_path / "bad.toml").write_text("name = 'x'\n[inputs]\n", encoding="utf-8")
    r = run_cli("diff", str(PAPER), str(tmp_path / "bad.toml"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "bad.toml: outputs: required key is missing" in r.stderr
