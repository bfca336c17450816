"""Frozen-time stability and controllability along the reference, for any controller.

At every sample k the tracking-error model is frozen at the reference operating point
(v_r(k), ω_r(k)) and sampled (:mod:`workbench.mpc.discrete`, proven equal to python-control's
``sample_system``): e(k+1) = A(k) e(k) + B(k) u(k), with the command (v, ω) = (v_ff, ω_ff) − u.
Linearising the controller's law around the reference, (v, ω) ≈ (v_r, ω_r) + K(k) e, the
frozen-time closed loop is

    e(k+1) = (A(k) − B(k) K(k)) e(k).

- **MPC** (any controller with ``command_gain(k)`` and ``model(k)``): K(k) is the first move of
  the closed form, A(k), B(k) its own prediction model — exactly the A(k) − B·K(k) of the issue.
- **Any other controller** (Kanayama, Samson, fuzzy …): K(k) by central differences of
  ``controller.step`` at robot poses placed at errors ±δ·e_i from the reference pose
  (``controller.reset()`` before each evaluation, so stateful laws are linearised from their reset
  state). ``offset_v``/``offset_omega`` record cmd(e = 0) − (v_r, ω_r): nonzero means the
  reference is not an equilibrium of the law and the linearisation is only indicative;
  ``differentiable`` is False where one-sided differences disagree (a kink, e.g. a law of the
  bearing atan2(e2, e1), undefined at e = 0): there the poles say nothing.

Per step: the closed-loop poles through ``control.poles`` of a discrete ``control.ss``, the
spectral radius (``unstable`` where it is ≥ 1), and the controllability matrix of (A(k), B(k))
from ``control.ctrb``: its singular-value ratio σ_min/σ_max and numerical rank at ``ctrb_tol``;
``controllable`` is False where the rank drops below 3 — at v_r = ω_r = 0 (Eq. 30's cusps) the
lateral error e2 cannot be influenced at all. A frozen-time spectral radius < 1 at every k is
indicative, not a proof, of stability of the time-varying loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np

from workbench.controllers import Controller
from workbench.mpc.discrete import discretise
from workbench.robot import Pose
from workbench.trajectory import Reference, RefPoint

#: Columns of the per-step table, in order (units in :data:`UNITS`).
COLUMNS = ("step", "t", "v_ref", "omega_ref", "k11", "k12", "k13", "k21", "k22", "k23", "offset_v", "offset_omega",
           "spectral_radius", "unstable", "pole1_re", "pole1_im", "pole2_re", "pole2_im", "pole3_re", "pole3_im",
           "ctrb_rank", "ctrb_sigma_ratio", "controllable", "differentiable")

UNITS = {"t": "s", "v_ref": "m/s", "omega_ref": "rad/s", "k11": "1/s", "k12": "1/s", "k13": "m/(s rad)",
         "k21": "rad/(s m)", "k22": "rad/(s m)", "k23": "1/s", "offset_v": "m/s", "offset_omega": "rad/s"}


@dataclass
class StabilityTable:
    """Per-step results (one array per column of :data:`COLUMNS`) and how they were made."""

    controller: str
    columns: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def unstable_steps(self) -> np.ndarray:
        """Steps whose frozen-time spectral radius is ≥ 1."""
        return self.columns["step"][self.columns["unstable"].astype(bool)]

    @property
    def uncontrollable_steps(self) -> np.ndarray:
        """Steps where (A(k), B(k)) is numerically not controllable (none recorded: empty)."""
        if "controllable" not in self.columns:
            return self.columns["step"][:0]
        return self.columns["step"][~self.columns["controllable"].astype(bool)]

    def summary(self) -> dict[str, Any]:
        """Max spectral radius, the unstable and uncontrollable steps."""
        c = self.columns
        return {"controller": self.controller, "steps": int(len(c["step"])),
                "max_spectral_radius": float(np.max(c["spectral_radius"])),
                "unstable_steps": self.unstable_steps.tolist(), "uncontrollable_steps": self.uncontrollable_steps.tolist(),
                "non_differentiable_steps": c["step"][~c["differentiable"].astype(bool)].tolist()}


def pose_at_error(ref: RefPoint, e: np.ndarray) -> Pose:
    """The robot pose whose tracking error against ``ref`` is ``e`` (inverse of Eq. 12).

    θ = θ_r − e3 and (x, y) = (x_r, y_r) − R(θ)ᵀ (e1, e2).

    Examples
    --------
    >>> from workbench.tracking import tracking_error
    >>> r = RefPoint(0, 0.0, 1.0, 2.0, 0.3, 0.2, 0.1)
    >>> p = pose_at_error(r, np.array([0.1, -0.2, 0.05]))
    >>> [round(v, 12) for v in tracking_error(p.x, p.y, p.theta, r.x, r.y, r.theta)[:3]]
    [0.1, -0.2, 0.05]
    """
    e1, e2, e3 = (float(v) for v in e)
    th = ref.theta - e3
    c, s = math.cos(th), math.sin(th)
    return Pose(ref.x - (c * e1 - s * e2), ref.y - (s * e1 + c * e2), th)


def numerical_gain(controller: Controller, ref: RefPoint, delta: float = 1e-5,
                   kink_tol: float = 1e-2) -> tuple[np.ndarray, np.ndarray, bool]:
    """K = ∂(v, ω)/∂e at e = 0 by central differences [(m/s, rad/s) per (m, m, rad)], the offset
    cmd(0) − (v_r, ω_r), and whether the law is differentiable there: the one-sided differences
    agree within ``kink_tol``·(1 + |K|). A law of the bearing atan2(e2, e1) (the paper's fuzzy
    heading error) is not: its linearisation at e = 0 does not exist and K is meaningless."""
    def cmd(e: np.ndarray) -> np.ndarray:
        controller.reset()
        return np.array(controller.step(ref.t, pose_at_error(ref, e), ref), dtype=float)

    c0 = cmd(np.zeros(3))
    k = np.empty((2, 3))
    smooth = True
    for i in range(3):
        d = np.zeros(3)
        d[i] = delta
        plus, minus = cmd(d), cmd(-d)
        k[:, i] = (plus - minus) / (2.0 * delta)
        forward, backward = (plus - c0) / delta, (c0 - minus) / delta
        smooth &= bool(np.all(np.abs(forward - backward) <= kink_tol * (1.0 + np.abs(k[:, i]))))
    return k, c0 - np.array((ref.v, ref.omega)), smooth


def controllability(a: np.ndarray, b: np.ndarray, tol: float) -> tuple[int, float]:
    """(numerical rank at relative ``tol``, σ_min/σ_max) of ``control.ctrb(a, b)``.

    Examples
    --------
    >>> controllability(np.eye(3), np.array([[0.1, 0], [0, 0], [0, 0.1]]), 1e-6)   # v_r = ω_r = 0
    (2, 0.0)
    """
    sv = np.linalg.svd(control.ctrb(a, b), compute_uv=False)
    ratio = float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0
    return int(np.sum(sv > tol * sv[0])), ratio


def analyse(controller: Controller, reference: Reference, ts: float, n: int | None = None, method: str = "euler",
            delta: float = 1e-5, ctrb_tol: float = 1e-4) -> StabilityTable:
    """The per-step frozen-time analysis of ``controller`` along ``reference`` (first ``n`` samples).

    Parameters
    ----------
    method : str
        Discretisation of the error model for controllers without their own (``euler`` is Eq. 25).
    delta : float
        Finite-difference step [m, m, rad] of the numerical linearisation.
    ctrb_tol : float
        Relative singular-value threshold of the controllability rank [-].
    """
    n = len(reference) if n is None else n
    own = hasattr(controller, "command_gain") and hasattr(controller, "model")
    rows = np.zeros((n, len(COLUMNS)))
    if not own:
        a_all, b_all = discretise(reference.v[:n], reference.omega[:n], ts, method)
    for k in range(n):
        r = reference.point(k)
        if own:
            a_h, b_h = controller.model(k)  # type: ignore[attr-defined]
            a, b = a_h[0], b_h[0]
            gain, offset, smooth = controller.command_gain(k), np.zeros(2), True  # type: ignore[attr-defined]
        else:
            a, b = a_all[k], b_all[k]
            gain, offset, smooth = numerical_gain(controller, r, delta)
        closed = control.ss(a - b @ gain, b, np.eye(3), np.zeros((3, 2)), dt=ts)
        poles = np.asarray(control.poles(closed), dtype=complex)
        poles = poles[np.argsort(-np.abs(poles), kind="stable")]
        rho = float(np.abs(poles).max())
        rank, ratio = controllability(a, b, ctrb_tol)
        rows[k] = (k, r.t, r.v, r.omega, *gain.ravel(), *offset, rho, rho >= 1.0,
                   *np.column_stack((poles.real, poles.imag)).ravel(), rank, ratio, rank == 3, smooth)
    columns = {name: rows[:, i] for i, name in enumerate(COLUMNS)}
    for name in ("step", "ctrb_rank"):
        columns[name] = columns[name].astype(int)
    for name in ("unstable", "controllable", "differentiable"):
        columns[name] = columns[name].astype(bool)
    meta = {"controller": controller.name, "gain": "own closed form" if own else f"central differences, delta = {delta:g}",
            "model": getattr(getattr(controller, "settings", None), "discretisation", method) if own else method,
            "ts": ts, "ctrb_tol": ctrb_tol}
    return StabilityTable(controller.name, columns, meta)


def write_csv(table: StabilityTable, path: Any) -> None:
    """The table as a CSV, one row per step (``True``/``False`` for flags)."""
    import csv

    from workbench.files import write_atomic

    def write(fh: Any) -> None:
        w = csv.writer(fh)
        names = list(table.columns)
        w.writerow(names)
        for i in range(len(table.columns["step"])):
            w.writerow([_fmt(table.columns[c][i]) for c in names])

    write_atomic(path, write)


def _fmt(value: Any) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "True" if value else "False"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return repr(float(value))


def run_stability(scenario: Any, names: list[str], options: dict[str, dict[str, Any]] | None = None,
                  method: str = "euler") -> tuple[Any, list[StabilityTable]]:
    """Load a scenario file, build the named controllers (all inputs validated first) and
    analyse each along the scenario's reference; returns (loaded scenario, tables)."""
    from workbench.runner import build_controllers, load_checked

    loaded = load_checked(scenario, options)
    sc = loaded.scenario
    built = build_controllers(loaded, names, options or {})
    reference = loaded.reference()
    return loaded, [analyse(c, reference, sc.simulation.ts, sc.n_steps, method) for c in built]
