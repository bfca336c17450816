"""The closed-loop simulation: one short loop at fixed Ts with preallocated arrays.

Per sample k: read the reference, call the controller on the (optionally noisy) pose (timed
alone with ``perf_counter_ns``),
apply the (optionally delayed) command through the actuator limits (Eqs. 9–10, identical for
every controller), record, integrate Eq. 6 with what the wheels produce (gain error, slip; see
:mod:`workbench.disturbance`).
Tracking errors are recomputed afterwards from the recorded poses (vectorised), so the loop
only does what the robot does. :func:`make_result` turns the loop's record into a
:class:`~workbench.results.Result` (the batched loop of :mod:`workbench.sweep.batch` uses it too).
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

import numpy as np

from workbench._version import __version__
from workbench.controllers import Controller
from workbench.disturbance import DisturbanceRun
from workbench.errors import SimulationError
from workbench.files import sha256_text
from workbench.kinematics import INTEGRATORS
from workbench.limits import apply_limits
from workbench.manifest import run_meta
from workbench.metrics import compute as compute_metrics
from workbench.results import Result
from workbench.robot import Pose
from workbench.scenario import LoadedScenario
from workbench.tracking import tracking_errors
from workbench.trajectory import Reference

__all__ = ["LOOP_COLUMNS", "Result", "make_result", "run_id_for", "simulate"]

#: Columns recorded inside the loop, in order.
LOOP_COLUMNS = ("x", "y", "theta", "v_cmd", "omega_cmd", "v", "omega", "s_right", "s_left", "saturated", "accel_limited")


def run_id_for(loaded: LoadedScenario, controller: Controller) -> str:
    """Deterministic id: hash of the scenario definition, controller name and parameters, and the
    workbench version — everything that determines the run."""
    key: dict[str, Any] = {
        "scenario": loaded.scenario.model_dump(mode="json"),
        "controller": controller.name,
        "params": controller.params,
        "workbench": __version__,
    }
    if key["scenario"].get("disturbance") is None:  # runs without disturbance keep their old ids
        key["scenario"].pop("disturbance", None)
    return sha256_text(json.dumps(key, sort_keys=True, default=str))[:16]


def simulate(loaded: LoadedScenario, controller: Controller, reference: Reference | None = None) -> Result:
    """Run ``controller`` on the scenario and return the recorded :class:`Result`."""
    sc = loaded.scenario
    ts, n, rb = sc.simulation.ts, sc.n_steps, sc.robot
    ref = reference if reference is not None else loaded.reference()
    advance = INTEGRATORS[sc.simulation.integrator]
    s_max, w_max, dmax, axle = rb.s_max, rb.omega_max, rb.max_wheel_acceleration * ts, rb.axle_length
    use_sat, use_acc = sc.limits.saturation, sc.limits.acceleration
    rec = np.empty((n, len(LOOP_COLUMNS)))
    ctime = np.empty(n, dtype=np.int64)
    diag = {name: np.full(n, np.nan) for name in controller.diagnostic_names}
    x, y, th = sc.initial.pose
    s_r, s_l = sc.initial.wheel_speeds
    dist = DisturbanceRun(sc.disturbance, n) if sc.disturbance is not None and sc.disturbance.is_active() else None
    controller.reset()
    clock = time.perf_counter_ns
    for k in range(n):
        r = ref.point(k)
        pose = Pose(*dist.measured(k, x, y, th)) if dist else Pose(x, y, th)
        t0 = clock()
        v_cmd, w_cmd = controller.step(r.t, pose, r)
        ctime[k] = clock() - t0
        if not (math.isfinite(v_cmd) and math.isfinite(w_cmd)):
            raise SimulationError(f"{sc.name}/{controller.name}: non-finite command ({v_cmd}, {w_cmd}) at step {k} (t = {r.t:g} s)")
        v_in, w_in = dist.delayed(k, v_cmd, w_cmd) if dist else (v_cmd, w_cmd)
        lim = apply_limits(v_in, w_in, s_r, s_l, s_max, w_max, dmax, axle,
                           use_saturation=use_sat, use_acceleration=use_acc)
        s_r, s_l = lim.s_right, lim.s_left
        rec[k] = (x, y, th, v_cmd, w_cmd, lim.v, lim.omega, s_r, s_l, lim.saturated, lim.accel_limited)
        for name in diag:
            diag[name][k] = controller.diagnostics.get(name, np.nan)
        v_act, w_act = dist.wheels(k, s_r, s_l, axle) if dist else (lim.v, lim.omega)
        x, y, th = advance(x, y, th, v_act, w_act, ts)
    return make_result(loaded, controller, ref, rec, ctime, diag)


def make_result(loaded: LoadedScenario, controller: Controller, ref: Reference, rec: np.ndarray,
                ctime: np.ndarray, diag: dict[str, np.ndarray]) -> Result:
    """The :class:`~workbench.results.Result` of a finished loop.

    ``rec`` holds one row per step in the order of :data:`LOOP_COLUMNS`, ``ctime`` the controller
    call times [ns], ``diag`` the controller's diagnostics. The tracking errors (Eqs. 11–14) are
    computed here from the recorded poses and the reference; the metrics from those errors.
    """
    sc = loaded.scenario
    n = len(rec)
    cols = {name: rec[:, i] for i, name in enumerate(LOOP_COLUMNS)}
    x, y, th = cols["x"], cols["y"], cols["theta"]
    xr, yr, thr = ref.x[:n].copy(), ref.y[:n].copy(), ref.theta[:n].copy()
    kappa = sc.robot.wheel_radius
    out = {
        "step": np.arange(n), "t": ref.t[:n].copy(), "x": x, "y": y, "theta": th,
        "x_ref": xr, "y_ref": yr, "theta_ref": thr,
        "v_ref": ref.v[:n].copy(), "omega_ref": ref.omega[:n].copy(),
        **tracking_errors(x, y, th, xr, yr, thr),
        "v_cmd": cols["v_cmd"], "omega_cmd": cols["omega_cmd"], "v": cols["v"], "omega": cols["omega"],
        "wheel_speed_right": cols["s_right"] / kappa, "wheel_speed_left": cols["s_left"] / kappa,
        "saturated": cols["saturated"].astype(bool), "accel_limited": cols["accel_limited"].astype(bool),
        "compute_time_s": ctime * 1e-9,
    }
    out["limited"] = out["saturated"] | out["accel_limited"]
    meta = run_meta(loaded, controller)
    if sc.disturbance is not None:
        meta.update(sc.disturbance.meta())
    values = compute_metrics(out, sc.simulation.ts, sc.metrics.settling_band, (cols["s_right"], cols["s_left"]))
    return Result(run_id_for(loaded, controller), controller.name, sc.name, out, diag, meta, values, sc.simulation.ts)
