"""One rule for where every command writes (workbench/outputs.py): --out, else a named folder
under the current directory; never beside an input, never inside the installed package."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import ROOT, run_cli
from workbench.errors import InputError
from workbench.outputs import DEFAULTS, checked_out, default_out, package_dir


def test_defaults_lie_under_the_current_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for command in DEFAULTS:
        assert default_out(command, "x").is_relative_to(tmp_path)
    assert default_out("report", "paper") == tmp_path / "reports" / "paper"
    assert default_out("sweep", "s") == tmp_path / "runs" / "sweeps" / "s"


@pytest.mark.parametrize("inside", [".", "report", "report/figures/x"])
def test_an_output_inside_the_package_is_refused(inside):
    with pytest.raises(InputError, match="inside the installed workbench package"):
        checked_out("run", "paper", package_dir() / inside)


def test_run_and_stability_write_under_the_current_directory_and_say_where(tmp_path):
    scenario = str(ROOT / "scenarios" / "paper.toml")
    res = run_cli("run", scenario, "--controller", "kanayama", "samson", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    out = tmp_path / "runs" / "paper"
    assert f"wrote {out / 'steps.csv'}" in res.stdout and (out / "runs.csv").is_file()
    res = run_cli("stability", scenario, "-c", "kanayama", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (out / "stability" / "stability_kanayama.svg").is_file() and str(out / "stability") in res.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs"]
    assert not (ROOT / "scenarios" / "paper").exists()                   # nothing beside the input


def test_cli_refuses_an_out_inside_the_package_with_one_located_line(tmp_path):
    target = package_dir() / "never"
    res = run_cli("run", str(ROOT / "scenarios" / "paper.toml"), "--out", str(target), cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().count("\n") == 0 and "argument --out" in res.stderr
    assert not target.exists()


def test_several_controller_names_after_one_option_and_a_typo_named(tmp_path):
    scenario = str(ROOT / "scenarios" / "paper.toml")
    res = run_cli("run", scenario, "--controller", "kanayama", "samsun", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert res.returncode == 2 and "unknown controller 'samsun' (did you mean 'samson'?)" in res.stderr
    assert not Path(tmp_path / "o").exists()


BAD_VERDICT = [
    ("approach_s = -1.0", r"verdict\.approach_s"),
    ("distances = []", r"verdict\.distances"),
    ("distances = [-0.5]", r"verdict\.distances"),
    ("bearings_deg = [nan]", r"verdict\.bearings_deg"),
    ('controllers = ["kanayama"]', r"verdict.*name two labels"),
    ('controllers = ["kanayama", "kanayma"]', r"verdict\.controllers\[1\]: unknown controller label 'kanayma'"),
    ('scenarios = ["papr"]', r"verdict\.scenarios\[0\]: unknown scenario 'papr' \(did you mean 'paper'\?\)"),
    ("distances = [" + ", ".join(str(d / 10) for d in range(1, 60)) + "]", r"more than 400"),
    ('[verdict.tuning]\nkanyama = "x"', r"verdict\.tuning\.kanyama: unknown controller label"),
]


@pytest.mark.parametrize("line, message", BAD_VERDICT)
def test_a_bad_verdict_table_is_located_and_writes_nothing(tmp_path, line, message):
    import re
    import shutil

    shutil.copy(ROOT / "scenarios" / "paper.toml", tmp_path / "paper.toml")
    (tmp_path / "spec.toml").write_text('[report]\nscenarios = ["paper.toml"]\nfigures = ["errors"]\n'
                                        '[[controllers]]\ntype = "kanayama"\n[[controllers]]\ntype = "samson"\n'
                                        f"[verdict]\n{line}\n", encoding="utf-8")
    res = run_cli("report", str(tmp_path / "spec.toml"), cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert re.search(message, res.stderr), res.stderr
    assert not (tmp_path / "reports").exists()
