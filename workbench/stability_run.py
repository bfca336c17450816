"""Frozen-time stability along a simulated run: the closed loop linearised at the errors the
robot actually had, not at zero error.

:mod:`workbench.stability` linearises every law at e = 0. A law of the bearing atan2(e2, e1) —
the paper's fuzzy heading error — has no linearisation there, so its poles at e = 0 say nothing.
Here, at every sample k of a run, the sampled nonlinear error map

    F(e) = e + Ts · f(e, u(e)),   f = (ω e2 − v + v_r cos e3,  −ω e1 + v_r sin e3,  ω_r − ω)

(the error dynamics behind the paper's Eq. 21, forward Euler as in Eq. 25, with (v, ω) = u(e)
the controller's command at the pose whose error is e) is differentiated by central differences
at the recorded error e*(k). Its Jacobian J(k) is the frozen-time closed loop around the
operating point; at e* = 0 it equals A(k) − B·K(k) of :mod:`workbench.stability`. The actuator
limits are left out, as in the analysis at zero error: where they act, J(k) describes the law,
not the limited loop. Eigenvalues come from ``control.poles`` of a discrete ``control.ss``.
"""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np

from workbench.controllers import Controller
from workbench.stability import StabilityTable, pose_at_error
from workbench.trajectory import Reference, RefPoint

COLUMNS = ("step", "t", "e1", "e2", "e3", "spectral_radius", "unstable", "pole1_re", "pole1_im", "pole2_re",
           "pole2_im", "pole3_re", "pole3_im", "differentiable")


def error_map(controller: Controller, ref: RefPoint, e: np.ndarray, ts: float) -> np.ndarray:
    """F(e) = e + Ts·f(e, u(e)) (see the module docstring) [m, m, rad].

    Examples
    --------
    >>> class Feedforward:
    ...     def reset(self): pass
    ...     def step(self, t, state, reference): return reference.v, reference.omega
    >>> r = RefPoint(0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.0)
    >>> [float(round(v, 12)) for v in error_map(Feedforward(), r, np.zeros(3), 0.1)]   # on the reference it stays
    [0.0, 0.0, 0.0]
    """
    controller.reset()
    v, w = controller.step(ref.t, pose_at_error(ref, e), ref)
    e1, e2, e3 = (float(x) for x in e)
    f = np.array((w * e2 - v + ref.v * math.cos(e3), -w * e1 + ref.v * math.sin(e3), ref.omega - w))
    return np.asarray(e, dtype=float) + ts * f


def jacobian(controller: Controller, ref: RefPoint, e: np.ndarray, ts: float, delta: float = 1e-5,
             kink_tol: float = 1e-2) -> tuple[np.ndarray, bool]:
    """∂F/∂e at ``e`` by central differences, and whether the one-sided differences agree."""
    f0 = error_map(controller, ref, e, ts)
    jac = np.empty((3, 3))
    smooth = True
    for i in range(3):
        d = np.zeros(3)
        d[i] = delta
        plus, minus = error_map(controller, ref, e + d, ts), error_map(controller, ref, e - d, ts)
        jac[:, i] = (plus - minus) / (2.0 * delta)
        fwd, bwd = (plus - f0) / delta, (f0 - minus) / delta
        smooth &= bool(np.all(np.abs(fwd - bwd) <= kink_tol * (1.0 + np.abs(jac[:, i]) / ts)))
    return jac, smooth


def analyse_run(controller: Controller, reference: Reference, ts: float, errors: np.ndarray,
                delta: float = 1e-5) -> StabilityTable:
    """Per step k: the Jacobian of the closed-loop error map at the run's error ``errors[k]``
    (shape n × 3: e1, e2, e3), its poles and spectral radius."""
    errors = np.asarray(errors, dtype=float)
    rows = np.zeros((len(errors), len(COLUMNS)))
    for k, e in enumerate(errors):
        r = reference.point(k)
        jac, smooth = jacobian(controller, r, e, ts, delta)
        poles = np.asarray(control.poles(control.ss(jac, np.zeros((3, 1)), np.eye(3), np.zeros((3, 1)), dt=ts)), dtype=complex)
        poles = poles[np.argsort(-np.abs(poles), kind="stable")]
        rho = float(np.abs(poles).max())
        rows[k] = (k, r.t, *e, rho, rho >= 1.0, *np.column_stack((poles.real, poles.imag)).ravel(), smooth)
    columns: dict[str, Any] = {name: rows[:, i] for i, name in enumerate(COLUMNS)}
    columns["step"] = columns["step"].astype(int)
    for name in ("unstable", "differentiable"):
        columns[name] = columns[name].astype(bool)
    meta = {"controller": controller.name, "gain": f"along the run, central differences, delta = {delta:g}",
            "model": "nonlinear error dynamics, forward Euler (Eq. 25)", "ts": ts}
    return StabilityTable(controller.name, columns, meta)


def run_along(loaded: Any, names: list[str], options: dict[str, dict[str, Any]]) -> list[StabilityTable]:
    """Simulate each named controller on the loaded scenario and analyse it along its run."""
    from workbench.runner import build_controllers
    from workbench.simulate import simulate

    sc = loaded.scenario
    reference = loaded.reference()
    tables = []
    for ctl in build_controllers(loaded, names, options):
        c = simulate(loaded, ctl, reference).columns
        tables.append(analyse_run(ctl, reference, sc.simulation.ts, np.column_stack([c["e1"], c["e2"], c["e3"]])))
    return tables
