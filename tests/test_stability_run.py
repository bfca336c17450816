"""Stability along a run: equals A − B·K at zero error, and gives the fuzzy law a linearisation."""

import numpy as np
import pytest

from tests.conftest import ROOT
from workbench.controllers import ControllerContext, build
from workbench.scenario import load_scenario
from workbench.simulate import simulate
from workbench.stability import analyse
from workbench.stability_run import analyse_run, jacobian
from workbench.trajectory import RefPoint


def _ctx(name):
    loaded = load_scenario(ROOT / "scenarios" / "figure8.toml")
    sc = loaded.scenario
    ref = sc.reference()
    return loaded, sc, ref, build(name, ControllerContext(sc.robot, sc.simulation.ts, ref))


def test_at_zero_error_the_run_analysis_equals_the_reference_analysis():
    """Kanayama on the figure-eight: J(k) at e = 0 has the spectral radius of A(k) − B·K(k)."""
    _, sc, ref, ctl = _ctx("kanayama")
    n = 60
    at_ref = analyse(ctl, ref, sc.simulation.ts, n)
    along = analyse_run(ctl, ref, sc.simulation.ts, np.zeros((n, 3)))
    # J(k) comes from central differences of the law (δ = 1e-5 in stability_run), A − B·K from the
    # law's own linearisation by the same differences: O(δ²) and ~1e-16/δ rounding, ≪ 1e-6
    assert along.columns["spectral_radius"] == pytest.approx(at_ref.columns["spectral_radius"], abs=1e-6)


def test_jacobian_of_the_feedforward_law_is_the_open_loop_error_dynamics():
    """u = (v_r, ω_r): ∂F/∂e at e = 0 is I + Ts·[[0, ω_r, 0], [−ω_r, 0, v_r], [0, 0, 0]] (the paper's Eq. 24/25)."""
    class Feedforward:
        name = "ff"

        def reset(self):
            pass

        def step(self, t, state, reference):
            return reference.v, reference.omega

    r = RefPoint(0, 0.0, 1.0, 0.5, 0.3, 0.25, 0.4)
    jac, smooth = jacobian(Feedforward(), r, np.zeros(3), 0.1)
    expected = np.eye(3) + 0.1 * np.array([[0, 0.4, 0], [-0.4, 0, 0.25], [0, 0, 0]])
    assert jac == pytest.approx(expected, abs=1e-8) and smooth


def test_fuzzy_law_is_differentiable_along_its_run_and_contracting_while_it_tracks():
    """At e = 0 the paper's fuzzy law has no linearisation; at the errors of its own run it has one.

    The law is piecewise smooth: it has kinks only where an input sits on a corner of a triangle or
    trapezoid, which the run's errors hit by chance alone (measured: differentiable at all 90 steps;
    0.9 tolerates a few). While it tracks (t ≥ 3 s, range error ≈ 2 cm) every frozen step contracts
    (spectral radius < 1; measured at most 0.91, median 0.77)."""
    loaded, sc, ref, ctl = _ctx("fuzzy")
    result = simulate(loaded, ctl, ref)
    c = result.columns
    errors = np.column_stack([c["e1"], c["e2"], c["e3"]])
    n = 120
    at_ref = analyse(ctl, ref, sc.simulation.ts, n)
    along = analyse_run(ctl, ref, sc.simulation.ts, errors[:n])
    assert not at_ref.columns["differentiable"].all()
    tracking = np.arange(n) >= 30                                       # after the approach
    assert along.columns["differentiable"][tracking].mean() > 0.9
    assert along.columns["spectral_radius"][tracking].max() < 1.0


def test_cli_along_run_writes_the_table_and_figure(tmp_path):
    from tests.conftest import run_cli

    res = run_cli("stability", "scenarios/figure8.toml", "-c", "fuzzy", "--along-run", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    assert "along its run: median spectral radius" in res.stdout
    import pandas as pd

    table = pd.read_csv(tmp_path / "stability_run_fuzzy.csv")
    assert len(table) == 301 and {"e1", "e2", "e3", "spectral_radius", "differentiable"} <= set(table.columns)
    assert (tmp_path / "stability_run_fuzzy.png").stat().st_size > 10_000
