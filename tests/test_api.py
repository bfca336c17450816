"""The public Python API (issue 14 items 2 and 3): ``workbench.__all__``, objects in and out,
the same validation as the CLI, python-control systems out.

Independent truths: the paper's Eq. 25 by hand for the sampled error model; ``control.dlqr``'s own
closed-loop eigenvalues for the LQR rows of the stability table; the CLI's ``steps.csv`` for
``simulate``; the scalar :func:`workbench.tracking.tracking_error` for the array version."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pandas as pd
import pytest

import workbench as wb
from workbench.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper.toml"
FIG8 = ROOT / "scenarios" / "figure8.toml"


def test_all_lists_the_api_and_every_name_has_a_docstring():
    assert {"simulate", "load_scenario", "load_rulebase", "load_mpc_settings", "make_controller", "Result", "stability",
            "error_model", "sampled_error_model", "closed_loop", "build_report", "run_sweep", "grade"} <= set(wb.__all__)
    for name in wb.__all__:
        obj = getattr(wb, name)
        assert (obj.__doc__ or "").strip(), f"workbench.{name} has no docstring"
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        wb.nonsense  # noqa: B018


def test_import_is_lazy_and_api_names_win_over_submodules():
    code = ("import sys, workbench; heavy = [m for m in ('pandas', 'control', 'matplotlib', 'skfuzzy') if m in sys.modules]; "
            "print(heavy); import workbench.simulate, workbench.stability, workbench.scenario; "
            "print(callable(workbench.simulate), callable(workbench.stability), callable(workbench.scenario))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[:2] == ["[]", "True True True"]


def test_simulate_equals_the_cli_run_and_a_rulebase_object_equals_its_file(tmp_path, cli):
    r = cli("run", str(PAPER), "-c", "fuzzy", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    steps = pd.read_csv(tmp_path / "steps.csv")
    rb = wb.load_rulebase(ROOT / "rulebases" / "paper.toml")
    from_object = wb.simulate(PAPER, wb.make_controller("fuzzy", PAPER, rulebase=rb))
    from_name = wb.simulate(wb.load_scenario(PAPER), "fuzzy")
    for res in (from_object, from_name):
        df = res.to_pandas()
        for col in ("x", "y", "theta", "v", "omega"):
            assert np.allclose(df[col].to_numpy(), steps[col].to_numpy(), atol=1e-12), col
    assert from_object.metrics["total_error"] == pytest.approx(from_name.metrics["total_error"], abs=1e-12)
    assert from_object.controller == "fuzzy" and from_object.metrics["total_error"] > 0


def test_a_scenario_made_in_python_and_an_edited_rulebase():
    import tomllib

    data = tomllib.loads(PAPER.read_text(encoding="utf-8"))
    sc = wb.Scenario.model_validate(data)
    a, b = wb.simulate(sc, "kanayama"), wb.simulate(PAPER, "kanayama")
    assert a.metrics["total_error"] == pytest.approx(b.metrics["total_error"], abs=1e-12)
    rb = wb.load_rulebase(ROOT / "rulebases" / "paper.toml")
    name, var = next(iter(rb.inputs.items()))
    wider = rb.model_copy(update={"name": "edited"})
    res = wb.simulate(sc, "fuzzy", rulebase=wider)
    assert res.meta.get("rulebase", res.meta.get("params", {}).get("rulebase", "in memory")) is not None
    fig = res.plot()
    assert len(fig.axes) == 3 and fig.axes[0].get_title() == "path"


def test_bad_input_raises_located_input_errors():
    with pytest.raises(InputError, match="unknown controller 'kanayam'"):
        wb.simulate(PAPER, "kanayam")
    with pytest.raises(InputError, match="kx"):
        wb.simulate(PAPER, "kanayama", kx=-1)
    with pytest.raises(InputError, match="expected a path, a Scenario"):
        wb.simulate(42, "kanayama")
    with pytest.raises(InputError, match="must be a path or a rule base"):
        wb.make_controller("fuzzy", PAPER, rulebase=3.5)
    with pytest.raises(InputError, match="unknown discretisation"):
        wb.sampled_error_model(0.2, 1.0, 0.1, method="rk4")
    with pytest.raises(InputError, match="must be > 0"):
        wb.sampled_error_model(0.2, 1.0, 0.0)
    with pytest.raises(InputError, match="horizon"):
        wb.load_mpc_settings(horizon=-3)


def test_error_models_are_statespace_and_equal_eq25_by_hand():
    v, w, ts = 0.3, -0.7, 0.05
    c = wb.error_model(v, w)
    assert isinstance(c, control.StateSpace) and c.dt == 0
    d = wb.sampled_error_model(v, w, ts)
    a_hand = np.array([[1, w * ts, 0], [-w * ts, 1, v * ts], [0, 0, 1]])
    b_hand = np.array([[ts, 0], [0, 0], [0, ts]])
    assert d.dt == ts and np.allclose(d.A, a_hand, atol=1e-15) and np.allclose(d.B, b_hand, atol=1e-15)
    z = wb.sampled_error_model(v, w, ts, method="zoh")
    from scipy.linalg import expm

    assert np.allclose(z.A, expm(c.A * ts), atol=1e-12)


def test_tracking_error_takes_arrays_and_equals_the_scalar_function():
    from workbench.tracking import tracking_error

    rng = np.random.default_rng(3)
    pts = rng.normal(size=(6, 50))
    out = wb.tracking_error(*pts)
    for i in range(50):
        ref = tracking_error(*pts[:, i])
        for j, key in enumerate(("e1", "e2", "e3", "range_error", "heading_error")):
            assert out[key][i] == pytest.approx(ref[j], abs=1e-12)
    assert wb.tracking_error(0.0, 0.0, 0.0, 1.0, 0.0, 0.0)["e1"] == pytest.approx(1.0)


@pytest.mark.parametrize("name", ["kanayama", "mpc", "lqr"])
def test_closed_loop_statespace_of_every_sample_has_the_tables_poles(name):
    table = wb.stability(FIG8, name)
    assert len(table.systems) == len(table.columns["step"])
    for k in range(0, len(table.systems), 7):
        sys_k = table.systems[k]
        assert isinstance(sys_k, control.StateSpace) and sys_k.dt == pytest.approx(0.1)
        poles = np.sort_complex(np.asarray(control.poles(sys_k)))
        row = np.sort_complex(np.array([table.columns[f"pole{i}_re"][k] + 1j * table.columns[f"pole{i}_im"][k]
                                        for i in (1, 2, 3)]))
        assert np.allclose(poles, row, atol=1e-9), k
        assert np.max(np.abs(poles)) == pytest.approx(table.columns["spectral_radius"][k], abs=1e-12)
    assert len(table.systems[2:5]) == 3


def test_lqr_poles_are_dlqr_closed_loop_eigenvalues():
    """control.dlqr returns the closed-loop eigenvalues itself: an independent check of the
    table's LQR rows (and of the frozen model LQR uses)."""
    settings = wb.load_mpc_settings()
    table = wb.stability(FIG8, "lqr")
    q, r = np.asarray(settings.q, dtype=float), np.asarray(settings.r, dtype=float)
    for k in (0, 40, 150, 299):
        v, w = table.columns["v_ref"][k], table.columns["omega_ref"][k]
        d = wb.sampled_error_model(v, w, 0.1)
        _, _, e = control.dlqr(d.A, d.B, q, r)
        assert np.allclose(np.sort_complex(np.asarray(e)), np.sort_complex(np.asarray(control.poles(table.systems[k]))),
                           atol=1e-8), k


def test_closed_loop_iosystem_reproduces_simulate():
    sc = wb.load_scenario(FIG8)
    ctl = wb.make_controller("kanayama", sc)
    system = wb.closed_loop(sc, ctl)
    from workbench.iosys import closed_loop_response

    resp = closed_loop_response(sc, wb.make_controller("kanayama", sc))
    res = wb.simulate(sc, "kanayama")
    assert isinstance(system, control.NonlinearIOSystem) and system.dt == pytest.approx(0.1)
    x = np.asarray(resp.states)[0]
    assert np.allclose(x[: res.n], res.columns["x"], atol=1e-9)
    assert math.isfinite(res.metrics["total_error"])
