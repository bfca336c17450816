"""Unicycle kinematics x' = v cos θ, y' = v sin θ, θ' = ω (paper Eq. 6) and its integrators.

Each integrator advances a pose over one sample ``ts`` [s] under a constant command (v, ω):
``arc`` (exact: the robot drives an arc of a circle, the default), ``euler`` (forward Euler)
and ``rk4`` (classical Runge–Kutta). Registry: :data:`INTEGRATORS`.
"""

from __future__ import annotations

import math
from typing import Callable

Step = Callable[[float, float, float, float, float, float], tuple[float, float, float]]


def unicycle(t: float, x: tuple[float, float, float], u: tuple[float, float], params: object = None) -> tuple[float, float, float]:
    """Right-hand side f(t, x, u) of Eq. 6, python-control's signature.

    Examples
    --------
    >>> unicycle(0.0, (0.0, 0.0, 0.0), (1.0, 0.5))
    (1.0, 0.0, 0.5)
    """
    return u[0] * math.cos(x[2]), u[0] * math.sin(x[2]), u[1]


def arc(x: float, y: float, theta: float, v: float, omega: float, ts: float) -> tuple[float, float, float]:
    """Exact integration of a constant (v, ω) over ``ts``: an arc of radius v/ω.

    1 − cos(ω·ts) is evaluated as 2 sin²(ω·ts/2), which has no cancellation for small turns, so the
    near-straight arcs are as accurate as the sharp ones; ω = 0 is the straight line exactly.

    Examples
    --------
    >>> [round(c, 6) for c in arc(0.0, 0.0, 0.0, 1.0, math.pi / 2, 1.0)]  # quarter circle, r = 2/π
    [0.63662, 0.63662, 1.570796]
    """
    dth = omega * ts
    if dth == 0.0:
        s, c = 1.0, 0.0
    else:
        half = math.sin(0.5 * dth)
        s = math.sin(dth) / dth          # sin(d)/d
        c = 2.0 * half * half / dth      # (1 − cos d)/d
    ct, st = math.cos(theta), math.sin(theta)
    d = v * ts
    return x + d * (s * ct - c * st), y + d * (s * st + c * ct), theta + dth


def euler(x: float, y: float, theta: float, v: float, omega: float, ts: float) -> tuple[float, float, float]:
    """Forward Euler step of Eq. 6.

    Examples
    --------
    >>> euler(0.0, 0.0, 0.0, 1.0, 1.0, 0.1)
    (0.1, 0.0, 0.1)
    """
    return x + ts * v * math.cos(theta), y + ts * v * math.sin(theta), theta + ts * omega


def rk4(x: float, y: float, theta: float, v: float, omega: float, ts: float) -> tuple[float, float, float]:
    """Classical fourth-order Runge–Kutta step of Eq. 6 under a constant command."""
    h2 = 0.5 * ts
    # θ(t) is linear in t under constant ω, so the stages only differ in the heading used.
    th1, th2, th4 = theta, theta + h2 * omega, theta + ts * omega
    cx = (math.cos(th1) + 4.0 * math.cos(th2) + math.cos(th4)) / 6.0
    cy = (math.sin(th1) + 4.0 * math.sin(th2) + math.sin(th4)) / 6.0
    return x + ts * v * cx, y + ts * v * cy, th4


INTEGRATORS: dict[str, Step] = {"arc": arc, "euler": euler, "rk4": rk4}
