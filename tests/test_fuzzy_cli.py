"""``workbench check / eval / inspect / convert / run --controller fuzzy`` driven as a user would:
results on good input; exit status 2, a located line, no traceback and nothing written on bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import ROOT, run_cli

DATA = ROOT / "tests" / "data" / "fuzzy"
PAPER = (ROOT / "rulebases" / "paper.toml").read_text()


def test_check_passes_every_shipped_rulebase() -> None:
    files = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "rulebases").glob("*.toml"))
    res = run_cli("check", *files, str(DATA / "steer.fis"))
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("ok:") == len(files) + 1 and "warning" not in res.stderr


def test_eval_prints_outputs_and_explains_and_both_engines_agree() -> None:
    fast = run_cli("eval", "rulebases/paper.toml", "range_error=0.05", "heading_error=-0.5", "--json")
    ref = run_cli("eval", "rulebases/paper.toml", "range_error=0.05", "heading_error=-0.5", "--json", "--engine", "skfuzzy")
    a, b = json.loads(fast.stdout), json.loads(ref.stdout)
    # The CLI prints each engine's value: measured 1e-16 (v) and 4e-6 rad/s (ω) apart here. 1e-3 is
    # 4e-5 of ω's 26 rad/s range; how close the fast engine must be is test_fuzzy_engines' business.
    for o in ("v", "omega"):
        assert abs(a["outputs"][o] - b["outputs"][o]) < 1e-3
    text = run_cli("eval", "rulebases/paper.toml", "range_error=2", "heading_error=0", "--explain")
    assert text.returncode == 0 and "v = " in text.stdout and "rule_7" in text.stdout
    assert "range_error = 2 is outside its universe and is clipped" in text.stderr


def test_inspect_prints_tables_and_writes_every_figure(tmp_path: Path) -> None:
    res = run_cli("inspect", "rulebases/coupled.toml", "--out", str(tmp_path), "--at", "range_error=0.1",
                  "--at", "heading_error=0.8")
    assert res.returncode == 0, res.stderr
    assert "variables and terms" in res.stdout and "rules" in res.stdout
    names = {p.name for p in tmp_path.glob("*.png")}
    assert {"coupled_mf_input_range_error.png", "coupled_curve_v.png", "coupled_rules_v.png",
            "coupled_firing_v.png", "coupled_curve_omega.png"} <= names


def test_convert_round_trip_through_fis(tmp_path: Path) -> None:
    fis, toml = tmp_path / "paper.fis", tmp_path / "paper.toml"
    assert run_cli("convert", "rulebases/paper.toml", str(fis)).returncode == 0
    assert run_cli("convert", str(fis), str(toml)).returncode == 0
    a = json.loads(run_cli("eval", "rulebases/paper.toml", "range_error=0.3", "heading_error=1", "--json").stdout)
    b = json.loads(run_cli("eval", str(toml), "range_error=0.3", "heading_error=1", "--json").stdout)
    for o in ("v", "omega"):
        # same system; .fis cannot hold lookup_refinement (32 comes back as the default 4), so the
        # fast engine's tables differ: measured 3e-6 apart; 1e-2 only says "the same controller"
        assert abs(a["outputs"][o] - b["outputs"][o]) < 1e-2


def test_run_fuzzy_records_hash_and_per_step_diagnostics(tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = run_cli("run", "scenarios/paper.toml", "--controller", "fuzzy", "--out", str(out),
                  "--set", "fuzzy.firing_diagnostics=true")
    assert res.returncode == 0, res.stderr
    runs, steps = pd.read_csv(out / "runs.csv"), pd.read_csv(out / "steps.csv")
    assert len(runs["rulebase_sha256"].iloc[0]) == 64 and runs["param_engine"].iloc[0] == "fast"
    for col in ("diag_no_rule_fired", "diag_inputs_clipped", "diag_top_v", "diag_top_rule_v", "diag_top_omega"):
        assert col in steps.columns
    # the CLI's run is the library's run (CSV keeps 10 significant digits)
    from workbench.runner import run_scenario

    (lib,) = run_scenario(ROOT / "scenarios" / "paper.toml", ["fuzzy"], {"fuzzy": {"firing_diagnostics": True}})
    assert runs["total_error"].iloc[0] == pytest.approx(lib.metrics["total_error"], rel=1e-9)


@pytest.mark.parametrize("args, expected", [
    (["eval", "rulebases/paper.toml", "rang_error=0.1", "heading_error=0"],
     "arguments: rang_error=0.1: unknown input 'rang_error' (did you mean 'range_error'?)"),
    (["eval", "rulebases/paper.toml", "range_error=0.1"], "missing input value(s): heading_error=VALUE"),
    (["eval", "rulebases/paper.toml", "range_error=abc", "heading_error=0"], "value 'abc' is not a number"),
    (["eval", str(DATA / "bad_sugeno.fis"), "e2=0", "e3=0"], "Type 'sugeno' is not supported"),
    (["check", str(DATA / "bad_truncated.fis")], "[Output1]: missing section (file truncated?)"),
    (["run", "scenarios/paper.toml", "--controller", "fuzzy", "--set", "fuzzy.engin=fast"],
     "engin: unknown key 'engin' (did you mean 'engine'?)"),
])
def test_bad_input_exits_2_with_located_line(tmp_path: Path, args: list[str], expected: str) -> None:
    res = run_cli(*args, cwd=ROOT)
    assert res.returncode == 2, res.stdout + res.stderr
    assert expected in res.stderr and "Traceback" not in res.stderr


def test_bad_rulebase_writes_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(PAPER.replace('if = { range_error = "VN" }', 'if = { range_error = "VM" }'))
    out = tmp_path / "out"
    for args in (["run", "scenarios/paper.toml", "--controller", "fuzzy", "--rulebase", str(bad), "--out", str(out)],
                 ["inspect", str(bad), "--out", str(out)], ["convert", str(bad), str(out / "x.fis")]):
        res = run_cli(*args)
        assert res.returncode == 2 and "rules[1].if.range_error: unknown term 'VM'" in res.stderr
        assert "Traceback" not in res.stderr
        assert not out.exists()


def test_no_rule_fired_policy_error_stops_the_run(tmp_path: Path) -> None:
    holey = tmp_path / "holey.toml"
    holey.write_text(PAPER.replace('terms.VBF = { shape = "trapmf", params = [0.1, 0.2, 1.0, 1.0] }',
                                   'terms.VBF = { shape = "trapmf", params = [0.9, 0.95, 1.0, 1.0] }'))
    res = run_cli("run", "scenarios/paper.toml", "--controller", "fuzzy", "--rulebase", str(holey),
                  "--set", "fuzzy.no_rule_fired=error", "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and "no fuzzy rule fired for output 'v'" in res.stderr and "Traceback" not in res.stderr


def test_convert_never_overwrites_its_input_or_an_existing_file(tmp_path):
    src = tmp_path / "rb.toml"
    src.write_text((ROOT / "rulebases" / "paper.toml").read_text())
    before = src.read_text()
    res = run_cli("convert", str(src), str(src))
    assert res.returncode == 2 and "is the input file" in res.stderr and src.read_text() == before
    (tmp_path / "out.fis").write_text("keep me")
    res = run_cli("convert", str(src), str(tmp_path / "out.fis"))
    assert res.returncode == 2 and "exists; pass --force" in res.stderr
    assert (tmp_path / "out.fis").read_text() == "keep me"
    assert run_cli("convert", str(src), str(tmp_path / "out.fis"), "--force").returncode == 0
    assert (tmp_path / "out.fis").read_text().startswith("[System]")
