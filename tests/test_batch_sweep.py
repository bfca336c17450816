"""Sweeps and grading run through the batch by default: a chunk gives the same rows batched or
not, runs.csv says which path each run took, and a run that cannot be batched or fails is
recorded on its own (independent truth: the same tasks through the one-run loop)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import ROOT
from workbench.batch.sizing import FIRST, GAIN, Sizer, memory_limit, run_bytes


def _tasks(tmp_path, controllers, samples=6):
    from workbench.sweep.plan import plan
    from workbench.sweep.spec import read_spec

    spec = tmp_path / "s.toml"
    spec.write_text(f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = {controllers!r}\n'
                    f'samples = {samples}\n[[axes]]\nlocation = "start.distance"\nrandom = "uniform"\n'
                    'low = 0.0\nhigh = 1.5\n'.replace("'", '"'))
    return plan(read_spec(spec)).tasks


def test_a_chunk_gives_the_same_rows_batched_or_not_and_says_which_path(tmp_path):
    from workbench.sweep.worker import run_chunk

    tasks = _tasks(tmp_path, ["kanayama", "fuzzy", "mpc", "mpc_qp"], samples=4)
    a, b = run_chunk(tasks, True, batch=True), run_chunk(tasks, True, batch=False)
    assert [o["row"]["run_id"] for o in a] == [t.run_id for t in tasks] == [o["row"]["run_id"] for o in b]
    for x, y, t in zip(a, b, tasks):
        assert x["row"]["path"] == ("loop" if t.controller == "mpc_qp" else "batch")
        assert y["row"]["path"] == "loop"
        # mpc_qp too: its reset() sets up a fresh OSQP solver, so a run does not depend on the
        # runs the same controller made before it (in whatever order the two paths take them)
        assert x["row"]["status"] == y["row"]["status"]
        if x["row"]["status"] == "ok":
            assert x["row"]["total_error"] == pytest.approx(y["row"]["total_error"], rel=1e-12)
            np.testing.assert_allclose(x["steps"]["x"], y["steps"]["x"], rtol=1e-12, atol=1e-12)


def test_runs_csv_has_the_path_column_and_no_batch_forces_the_loop(tmp_path):
    import pandas as pd

    from workbench.sweep.engine import run_sweep

    spec = tmp_path / "s.toml"
    spec.write_text(f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama"]\n'
                    'samples = 4\n[[axes]]\nlocation = "start.distance"\nrandom = "uniform"\nlow = 0.0\nhigh = 1.5\n')
    run_sweep(spec, tmp_path / "a", workers=1)
    run_sweep(spec, tmp_path / "b", workers=1, batch=False)
    a, b = pd.read_csv(tmp_path / "a" / "runs.csv"), pd.read_csv(tmp_path / "b" / "runs.csv")
    assert set(a["path"]) == {"batch"} and set(b["path"]) == {"loop"}
    np.testing.assert_allclose(a.sort_values("run_id")["total_error"], b.sort_values("run_id")["total_error"], rtol=1e-12)


def test_the_cli_flag_no_batch_forces_the_loop(tmp_path, cli):
    import pandas as pd

    spec = tmp_path / "s.toml"
    spec.write_text(f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama"]\n'
                    'samples = 4\n[[axes]]\nlocation = "start.distance"\nrandom = "uniform"\nlow = 0.0\nhigh = 1.5\n')
    for flag, path in (("--batch", "batch"), ("--no-batch", "loop")):
        done = cli("sweep", str(spec), "--workers", "1", "--no-report", "-o", str(tmp_path / flag), flag)
        assert done.returncode == 0, done.stderr
        assert set(pd.read_csv(tmp_path / flag / "runs.csv")["path"]) == {path}


@pytest.mark.parametrize("policy,engine", [("error", "fast"), ("hold", "fast"), ("default", "fast"), ("error", "exact")])
def test_a_rule_base_with_a_hole_fails_or_holds_run_by_run_as_the_loop(tmp_path, policy, engine):
    """paper.toml without its VBF rule: no rule fires for v beyond 0.2 m. Under "error" the runs
    that get there fail with the loop's own message and the others finish; "hold" and "default"
    fill v per run; batched or not alike."""
    from workbench.sweep.worker import run_chunk

    text = (ROOT / "rulebases" / "paper.toml").read_text(encoding="utf-8")
    hole = '[[rules]]\nif = { range_error = "VBF" }\nthen = { v = "VVF" }\n'
    assert hole in text
    rb = tmp_path / "hole.toml"
    rb.write_text(text.replace(hole, "").replace('no_rule_fired = "hold"', f'no_rule_fired = "{policy}"'), encoding="utf-8")
    spec = tmp_path / "s.toml"
    spec.write_text(f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["fuzzy"]\nsamples = 4\n'
                    f'[options.fuzzy]\nrulebase = "{rb.as_posix()}"\nengine = "{engine}"\n'
                    '[[axes]]\nlocation = "start.distance"\nrandom = "uniform"\nlow = 0.0\nhigh = 0.4\n')
    from workbench.sweep.plan import plan
    from workbench.sweep.spec import read_spec

    tasks = plan(read_spec(spec)).tasks
    a, b = run_chunk(tasks, True, batch=True), run_chunk(tasks, True, batch=False)
    assert {o["row"]["path"] for o in a} == {"batch"}
    statuses = [o["row"]["status"] for o in a]
    if policy == "error":
        assert "failed" in statuses and "no fuzzy rule fired for output 'v'" in next(
            o["row"]["error"] for o in a if o["row"]["status"] == "failed")
    else:
        assert set(statuses) == {"ok"}
    for x, y in zip(a, b):
        assert (x["row"]["status"], x["row"]["error"]) == (y["row"]["status"], y["row"]["error"])
        if x["row"]["status"] == "ok":
            np.testing.assert_allclose(x["steps"]["v_cmd"], y["steps"]["v_cmd"], rtol=1e-12, atol=1e-12)
            assert x["row"]["total_error"] == pytest.approx(y["row"]["total_error"], rel=1e-12)


def test_batch_sizes_come_from_memory_and_measured_throughput():
    assert run_bytes(301, 2) == 8 * 301 * 45
    assert 1 <= memory_limit(301, 2) and memory_limit(10**9, 0) == 1
    s = Sizer()
    assert s.size("K", 301, 0) == min(FIRST, memory_limit(301, 0))
    s.measured("K", 301, FIRST, 1.0)                 # first measurement: double
    assert s.states[("K", 301)].size == 2 * FIRST
    s.measured("K", 301, 2 * FIRST, 2.0 / (1.01 * GAIN))      # throughput rose by GAIN: double again
    assert s.states[("K", 301)].size == 4 * FIRST
    s.measured("K", 301, 4 * FIRST, 4.0)             # no longer pays: back one step, settled
    assert s.states[("K", 301)].size == 2 * FIRST and s.states[("K", 301)].settled
    s.measured("K", 301, 10, 0.001)                  # a partial batch changes nothing
    assert s.states[("K", 301)].size == 2 * FIRST
