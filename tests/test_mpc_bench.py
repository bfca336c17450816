"""The MPC benchmark suite runs and reports every promised figure (no timing assertions)."""

from __future__ import annotations

import math

from workbench.bench.mpc import HORIZONS, suite


def test_quick_suite_reports_all_figures() -> None:
    """Closed form, python-control-built and QP step for every h, control.optimal, and the h exponent."""
    figures = {f.name: f for f in suite(quick=True)}
    for h in HORIZONS:
        for kind in ("closed_form", "python_control"):
            assert f"mpc_step_{kind}_h{h}" in figures
        assert f"mpc_qp_step_h{h}" in figures
    assert "mpc_step_control_optimal_h4" in figures
    assert "lqr_step" in figures and "lqr_gain_schedule_build" in figures   # issue 14: LQR beside the MPC
    exp = figures["mpc_closed_form_h_exponent"]
    assert math.isfinite(exp.value) and exp.target_met is not None
    assert all(math.isfinite(f.value) and f.value > 0 for n, f in figures.items() if n != "mpc_closed_form_h_exponent")
