"""Batched simulation: many runs of the same controller on the same reference stepped together
over arrays, with results equal to the one-run loop of :func:`workbench.simulate.simulate`
(tested to the last few ulps; NumPy's and libm's sin/cos may differ in the last bit).

It pays where the per-run cost is the Python loop itself, as for the classical laws, and a
Monte Carlo sweep runs hundreds of them from different start poses. A law joins through
:data:`BATCH_LAWS` (controller name → vectorised law); a controller without one, or a run with an
active disturbance, takes the one-run loop. The steps per sample are those of the one-run loop:
tracking errors (Eqs. 11–12), the law, Eq. 9, Eq. 10, exact arc integration (Eq. 6).
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Sequence

import numpy as np

from workbench.controllers import Controller
from workbench.errors import SimulationError
from workbench.scenario import LoadedScenario
from workbench.simulate import LOOP_COLUMNS, Result, make_result
from workbench.trajectory import Reference

Law = Callable[[Controller, np.ndarray, np.ndarray, np.ndarray, float, float], tuple[np.ndarray, np.ndarray]]


def _wrap(a: np.ndarray) -> np.ndarray:
    """:func:`workbench.tracking.wrap` elementwise, with the same fmod."""
    a = np.fmod(a + math.pi, 2.0 * math.pi)
    a = np.where(a <= 0.0, a + 2.0 * math.pi, a)
    return a - math.pi


def kanayama_batch(ctl: Any, e1: np.ndarray, e2: np.ndarray, e3: np.ndarray, vr: float, wr: float) -> tuple[np.ndarray, np.ndarray]:
    """The Kanayama law of :class:`workbench.controllers.classical.Kanayama` over arrays [m/s, rad/s]."""
    kx, ky, kth = ctl.gains.kx, ctl.gains.ky, ctl.gains.ktheta
    damp = vr if ctl.gains.signed_damping else abs(vr)
    return vr * np.cos(e3) + kx * e1, wr + vr * ky * e2 + damp * kth * np.sin(e3)


#: controller name → vectorised law.
BATCH_LAWS: dict[str, Law] = {"kanayama": kanayama_batch}


def can_batch(loaded: LoadedScenario, controller: Controller) -> bool:
    """Whether ``simulate_batch`` handles this run (a batch law, arc integration, no active disturbance)."""
    sc = loaded.scenario
    return controller.name in BATCH_LAWS and sc.simulation.integrator == "arc" and \
        (sc.disturbance is None or not sc.disturbance.is_active())


def simulate_batch(runs: Sequence[LoadedScenario], controller: Controller, reference: Reference) -> list[Result]:
    """Simulate ``runs`` (same reference, sampling, robot and limits; any initial state) together.

    The compute time recorded per step is the batched law's time divided by the batch size [s].
    """
    sc = runs[0].scenario
    ts, n, rb = sc.simulation.ts, sc.n_steps, sc.robot
    s_max, w_max, dmax, axle = rb.s_max, rb.omega_max, rb.max_wheel_acceleration * ts, rb.axle_length
    use_sat, use_acc = sc.limits.saturation, sc.limits.acceleration
    law = BATCH_LAWS[controller.name]
    m = len(runs)
    x, y, th = (np.array([r.scenario.initial.pose[i] for r in runs], dtype=float) for i in range(3))
    s_r, s_l = (np.array([r.scenario.initial.wheel_speeds[i] for r in runs], dtype=float) for i in range(2))
    rec = np.empty((m, n, len(LOOP_COLUMNS)))
    ctime = np.empty(n, dtype=np.int64)
    clock = time.perf_counter_ns
    for k in range(n):
        r = reference.point(k)
        t0 = clock()
        dx, dy = r.x - x, r.y - y
        c, s = np.cos(th), np.sin(th)
        v_cmd, w_cmd = law(controller, c * dx + s * dy, -s * dx + c * dy, _wrap(r.theta - th), r.v, r.omega)
        ctime[k] = (clock() - t0) // m
        if not (np.isfinite(v_cmd).all() and np.isfinite(w_cmd).all()):
            raise SimulationError(f"{sc.name}/{controller.name}: non-finite command at step {k} (t = {r.t:g} s)")
        v, w = v_cmd, w_cmd
        sat = np.zeros(m, dtype=bool)
        if use_sat:
            alpha = np.maximum(np.maximum(np.abs(v) / s_max, np.abs(w) / w_max), 1.0)
            sat = alpha > 1.0
            v, w = np.where(sat, v / alpha, v), np.where(sat, w / alpha, w)
        half = 0.5 * w * axle
        tr, tl = v + half, v - half
        acc = np.zeros(m, dtype=bool)
        if use_acc:
            cr, cl = tr - s_r, tl - s_l
            lr, ll = np.abs(cr) > dmax, np.abs(cl) > dmax
            tr = np.where(lr, s_r + np.copysign(dmax, cr), tr)
            tl = np.where(ll, s_l + np.copysign(dmax, cl), tl)
            acc = lr | ll
            v, w = np.where(acc, 0.5 * (tr + tl), v), np.where(acc, (tr - tl) / axle, w)
        s_r, s_l = tr, tl
        rec[:, k] = np.stack([x, y, th, v_cmd, w_cmd, v, w, s_r, s_l, sat, acc], axis=1)
        dth = w * ts
        straight = dth == 0.0
        safe = np.where(straight, 1.0, dth)
        hs = np.sin(0.5 * safe)
        sinc = np.where(straight, 1.0, np.sin(safe) / safe)
        cosc = np.where(straight, 0.0, 2.0 * hs * hs / safe)
        ct, st = np.cos(th), np.sin(th)
        d = v * ts
        x, y, th = x + d * (sinc * ct - cosc * st), y + d * (sinc * st + cosc * ct), th + dth
    return [make_result(run, controller, reference, rec[i], ctime.copy(), {}) for i, run in enumerate(runs)]
