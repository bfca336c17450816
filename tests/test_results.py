"""Tidy results: CSV round trip with dtypes, atomic writes."""

import pandas as pd
import pytest

from tests.conftest import ROOT
from workbench.files import write_atomic
from workbench.results import STEP_COLUMNS, load
from workbench.runner import run_scenario


def test_written_csvs_load_with_categoricals_and_all_columns(tmp_path):
    results = run_scenario(ROOT / "scenarios" / "paper.toml", ["kanayama", "samson"], out=tmp_path)
    steps, runs = load(tmp_path)
    assert len(steps) == 602 and len(runs) == 2
    assert set(STEP_COLUMNS) <= set(steps.columns)
    for col in ("run_id", "controller", "scenario"):
        assert isinstance(steps[col].dtype, pd.CategoricalDtype)
        assert isinstance(runs[col].dtype, pd.CategoricalDtype)
    assert steps["limited"].dtype == bool and steps["step"].dtype == "int64"
    for col in ("total_error", "iae", "ise", "rms_error", "max_error", "settling_time", "mean_error_after_transient",
                "control_effort", "limited_share", "compute_time_median_s", "compute_time_p95_s",
                "compute_time_max_s", "deadline_misses", "scenario_sha256", "version_numpy", "version_scikit-fuzzy"):
        assert col in runs.columns
    # the CSV holds what the run computed
    by = runs.set_index(runs["controller"].astype(str))
    assert by.loc["samson", "total_error"] == pytest.approx(results[1].metrics["total_error"], rel=1e-9)
    grouped = steps.groupby("controller", observed=True)["range_error"].sum()
    assert grouped["kanayama"] == pytest.approx(by.loc["kanayama", "total_error"], rel=1e-8)
    assert (tmp_path / "manifest.json").exists()


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path):
    target = tmp_path / "runs.csv"
    target.write_text("old\n")

    def boom(fh):
        fh.write("half a")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_atomic(target, boom)
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["runs.csv"]
