"""The robot side of the lockstep loop over B runs at once: limits (Eqs. 9–10), disturbances and
the integrators of Eq. 6, each run with its own values.

Every function is the elementwise twin of the one-run code it names, written in the same order
of operations so that the batched loop reproduces the single run (:mod:`workbench.limits`,
:mod:`workbench.disturbance`, :mod:`workbench.kinematics`). Runs of one batch share the number
of samples and the integrator; everything else (robot limits, sample time, which limits are on,
the disturbance and its seed) is per run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from workbench.disturbance import DisturbanceRun
from workbench.scenario import LoadedScenario

Arr = np.ndarray


def wrap(a: Arr) -> Arr:
    """:func:`workbench.tracking.wrap` elementwise, with the same ``fmod`` (to (−π, π])."""
    a = np.fmod(a + math.pi, 2.0 * math.pi)
    a = np.where(a <= 0.0, a + 2.0 * math.pi, a)
    return a - math.pi


def errors(rx: Arr, ry: Arr, rth: Arr, x: Arr, y: Arr, th: Arr) -> tuple[Arr, Arr, Arr]:
    """e1, e2, e3 of :func:`workbench.tracking.tracking_error` over arrays (Eqs. 11–12)."""
    dx, dy = rx - x, ry - y
    c, s = np.cos(th), np.sin(th)
    return c * dx + s * dy, -s * dx + c * dy, wrap(rth - th)


def arc(x: Arr, y: Arr, th: Arr, v: Arr, w: Arr, ts: Arr) -> tuple[Arr, Arr, Arr]:
    """:func:`workbench.kinematics.arc` elementwise (ω·Ts = 0 is the straight line exactly)."""
    dth = w * ts
    straight = dth == 0.0
    safe = np.where(straight, 1.0, dth)
    half = np.sin(0.5 * safe)
    s = np.where(straight, 1.0, np.sin(safe) / safe)
    c = np.where(straight, 0.0, 2.0 * half * half / safe)
    ct, st = np.cos(th), np.sin(th)
    d = v * ts
    return x + d * (s * ct - c * st), y + d * (s * st + c * ct), th + dth


def euler(x: Arr, y: Arr, th: Arr, v: Arr, w: Arr, ts: Arr) -> tuple[Arr, Arr, Arr]:
    """:func:`workbench.kinematics.euler` elementwise."""
    return x + ts * v * np.cos(th), y + ts * v * np.sin(th), th + ts * w


def rk4(x: Arr, y: Arr, th: Arr, v: Arr, w: Arr, ts: Arr) -> tuple[Arr, Arr, Arr]:
    """:func:`workbench.kinematics.rk4` elementwise."""
    h2 = 0.5 * ts
    th1, th2, th4 = th, th + h2 * w, th + ts * w
    cx = (np.cos(th1) + 4.0 * np.cos(th2) + np.cos(th4)) / 6.0
    cy = (np.sin(th1) + 4.0 * np.sin(th2) + np.sin(th4)) / 6.0
    return x + ts * v * cx, y + ts * v * cy, th4


INTEGRATORS: dict[str, Callable[..., tuple[Arr, Arr, Arr]]] = {"arc": arc, "euler": euler, "rk4": rk4}


def _per_run(runs: Sequence[LoadedScenario], get: Callable[[LoadedScenario], float]) -> Arr:
    return np.array([get(r) for r in runs], dtype=float)


@dataclass
class Limited:
    """The batched :class:`workbench.limits.Limited`."""

    v: Arr
    omega: Arr
    s_right: Arr
    s_left: Arr
    saturated: Arr
    accel_limited: Arr


class Plant:
    """State, limits and disturbances of B runs (the scenario's values, run by run)."""

    def __init__(self, runs: Sequence[LoadedScenario]):
        scs = [r.scenario for r in runs]
        n = scs[0].n_steps
        self.ts = _per_run(runs, lambda r: r.scenario.simulation.ts)
        self.s_max = _per_run(runs, lambda r: r.scenario.robot.s_max)
        self.w_max = _per_run(runs, lambda r: r.scenario.robot.omega_max)
        self.dmax = _per_run(runs, lambda r: r.scenario.robot.max_wheel_acceleration * r.scenario.simulation.ts)
        self.axle = _per_run(runs, lambda r: r.scenario.robot.axle_length)
        self.use_sat = np.array([s.limits.saturation for s in scs])
        self.use_acc = np.array([s.limits.acceleration for s in scs])
        self.x, self.y, self.th = (np.array([s.initial.pose[i] for s in scs], dtype=float) for i in range(3))
        self.s_r, self.s_l = (np.array([s.initial.wheel_speeds[i] for s in scs], dtype=float) for i in range(2))
        self.advance = INTEGRATORS[scs[0].simulation.integrator]
        b = len(scs)
        dist = [DisturbanceRun(s.disturbance, n) if s.disturbance is not None and s.disturbance.is_active() else None
                for s in scs]
        self.disturbed = np.array([d is not None for d in dist])
        self.noise = np.zeros((n, 3, b))      # the seeded draws of each run's own DisturbanceRun
        self.factor = np.ones((n, 2, b))
        self.delay = np.zeros(b, dtype=int)
        for i, d in enumerate(dist):
            if d is not None:
                self.noise[:, :, i], self.factor[:, :, i] = np.array(d.noise), np.array(d.factor)
                self.delay[i] = d.settings.delay
        self._queue = np.zeros((2, n + int(self.delay.max(initial=0)), b))
        self._cols = np.arange(b)

    def measured(self, k: int) -> tuple[Arr, Arr, Arr]:
        """The pose each controller sees at sample ``k`` (the true one where nothing is disturbed)."""
        nx, ny, nt = self.noise[k]
        on = self.disturbed
        return np.where(on, self.x + nx, self.x), np.where(on, self.y + ny, self.y), np.where(on, self.th + nt, self.th)

    def delayed(self, k: int, v: Arr, w: Arr) -> tuple[Arr, Arr]:
        """Queue the commands of sample ``k`` at k + delay (per run); the ones to apply now."""
        self._queue[0, k + self.delay, self._cols] = v
        self._queue[1, k + self.delay, self._cols] = w
        return self._queue[0, k].copy(), self._queue[1, k].copy()

    def limit(self, v: Arr, w: Arr) -> Limited:
        """:func:`workbench.limits.apply_limits` per run, from the current wheel speeds."""
        alpha = np.maximum(np.maximum(np.abs(v) / self.s_max, np.abs(w) / self.w_max), 1.0)
        sat = self.use_sat & (alpha > 1.0)
        v, w = np.where(sat, v / alpha, v), np.where(sat, w / alpha, w)
        half = 0.5 * w * self.axle
        tr, tl = v + half, v - half
        cr, cl = tr - self.s_r, tl - self.s_l
        lr, ll = self.use_acc & (np.abs(cr) > self.dmax), self.use_acc & (np.abs(cl) > self.dmax)
        tr = np.where(lr, self.s_r + np.copysign(self.dmax, cr), tr)
        tl = np.where(ll, self.s_l + np.copysign(self.dmax, cl), tl)
        acc = lr | ll
        v, w = np.where(acc, 0.5 * (tr + tl), v), np.where(acc, (tr - tl) / self.axle, w)
        return Limited(v, w, tr, tl, sat, acc)

    def step(self, k: int, lim: Limited) -> None:
        """Take the limited command of sample ``k`` through the wheels (gain error, slip) and
        integrate Eq. 6 over one sample."""
        self.s_r, self.s_l = lim.s_right, lim.s_left
        fr, fl = self.factor[k]
        sr, sl = self.s_r * fr, self.s_l * fl
        on = self.disturbed
        v = np.where(on, 0.5 * (sr + sl), lim.v)
        w = np.where(on, (sr - sl) / self.axle, lim.omega)
        self.x, self.y, self.th = self.advance(self.x, self.y, self.th, v, w, self.ts)
