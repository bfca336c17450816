"""``workbench diff``: a changed term and a changed rule are found, control surfaces compared,
identical rule bases say so, and the figures and pages are written."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import run_cli
from workbench.fuzzy.io import load, loads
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


# -- free-standing systems, Sugeno outputs, bindings, operators and hedges ------------------------

TIPPING = ROOT / "rulebases" / "examples" / "tipping.toml"
SUGENO = ROOT / "rulebases" / "examples" / "tipper_sugeno.toml"


def test_free_standing_systems_compare_hedges_operators_and_surfaces():
    """The tutorial against itself with rule 2 hedged ("very average": μ²) and the OR s-norm
    changed. By hand at quality 0, service 5: rule 1 (poor OR poor) fires max(1, 0) = 1 either
    way (probabilistic sum: 1 + 0 − 0 = 1), rule 2 fires 1 (very: 1² = 1), so that point does not move; at
    service 2.5, μ_average = 0.5 becomes 0.25 and the tip moves."""
    text = TIPPING.read_text(encoding="utf-8")
    b = loads(text.replace('if = { service = "average" }', 'if = { service = "very average" }')
              .replace('or = "max"', 'or = "probabilistic_sum"'), "b.toml")
    d = diff_rulebases(load(TIPPING), b, ("tutorial", "mine"))
    assert d.settings == [("or", "max", "probabilistic_sum")]
    assert d.binding == []   # neither binds: nothing to compare, and no "binding" section
    assert [(r.status, r.text_a, r.text_b) for r in d.rules] == [
        ("removed", "if service is average then tip is medium", ""),
        ("added", "", "if service is very average then tip is medium")]
    (s,) = d.surfaces
    assert s["inputs"] == ("quality", "service") and s["max_abs"] > 0.5 and s["unit"] == "%"
    a = load(TIPPING)
    assert b.evaluate(quality=0.0, service=5.0) == a.evaluate(quality=0.0, service=5.0)
    assert (a.firing(quality=0.0, service=2.5)["rule_2"], b.firing(quality=0.0, service=2.5)["rule_2"]) == (0.5, 0.25)
    md = diff_markdown(d)
    assert "- or: max → probabilistic_sum" in md and "Robot binding" not in md
    assert "added: if service is very average then tip is medium" in md


def test_bindings_are_compared():
    """paper.toml binds v in command mode; a copy in correction mode with another default, and a
    copy without its [binding] (free-standing; its names are not the by-name binding's)."""
    text = PAPER.read_text(encoding="utf-8")
    changed = text.replace('v = {command = "v", mode = "command", default = 0.0}',
                           'v = {command = "v", mode = "correction", default = 0.1}')
    assert changed != text
    d = diff_rulebases(load(PAPER), loads(changed, "b.toml"))
    assert d.binding == ["v: drives v (command), default 0 → drives v (correction), default 0.1"] and not d.same
    assert "## Robot binding\n\n- v: drives v (command), default 0 → drives v (correction), default 0.1" in diff_markdown(d)
    renamed = loads(TIPPING.read_text(encoding="utf-8"), "t.toml")
    assert diff_rulebases(load(PAPER), renamed).binding == ["bound to the robot → no binding (free-standing)"]


def test_sugeno_outputs_diff_without_membership_figures(tmp_path):
    """A Sugeno consequent changed: the term change is listed, the curve difference is drawn,
    no membership overlay of constant/linear terms. By hand at service 2, food 1 (see the file's
    comment): the firings are 1, 0.13534, 6.66e-7, so a cheap tip of 6 instead of 5 moves the tip
    by 1/(1 + 0.13534 + 6.66e-7) = 0.8808 there."""
    text = SUGENO.read_text(encoding="utf-8")
    mine = tmp_path / "mine.toml"
    mine.write_text(text.replace('terms.cheap = { shape = "constant", params = [5.0] }',
                                 'terms.cheap = { shape = "constant", params = [6.0] }'), encoding="utf-8")
    a, b = load(SUGENO), load(mine)
    d = diff_rulebases(a, b)
    (v,) = [v for v in d.variables if v.status == "changed"]
    assert v.changes == ["term cheap: constant [5] → constant [6]"]
    assert b.evaluate(service=2.0, food=1.0)["tip"] - a.evaluate(service=2.0, food=1.0)["tip"] == \
        pytest.approx(1 / (1 + 0.1353352832 + 6.66e-7), rel=1e-5)
    r = run_cli("diff", str(SUGENO), str(mine), "--out", str(tmp_path / "d"))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == ["diff.html", "diff.md", "surface_tip.png"]


def test_type_change_is_a_setting():
    d = diff_rulebases(load(ROOT / "rulebases" / "examples" / "tipper.toml"), load(SUGENO))
    assert ("type", "mamdani", "sugeno") in d.settings
    assert ("defuzzification", "centroid", "wtaver") in d.settings
