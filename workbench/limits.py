"""Actuator limits applied identically after every controller (paper Eqs. 9 and 10).

Eq. 9 scales (v, ω) by α = max(|v|/S_max, |ω|/Ω_max, 1), which keeps the curvature ω/v.
Eq. 10 then lets each wheel-centre speed change by at most β_max·Ts per sample.

Note: Eq. 9 bounds |v| and |ω| separately, not each wheel: after it a wheel may still turn at up
to S_max + Ω_max·D/2. That is the paper's law and we keep it; ``wheel_speed_*`` columns in
``steps.csv`` show what the wheels did.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Limited:
    """The command after the limits, and which limit changed it."""

    v: float
    omega: float
    s_right: float
    s_left: float
    saturated: bool
    accel_limited: bool


def saturate(v: float, omega: float, s_max: float, omega_max: float) -> tuple[float, float, bool]:
    """Eq. 9: scale (v, ω) by α = max(|v|/S_max, |ω|/Ω_max, 1); returns (v, ω, α > 1).

    Examples
    --------
    >>> saturate(1.0, 2.0, 0.5, 13.0)   # α = 2: both halved, curvature 2 kept
    (0.5, 1.0, True)
    >>> saturate(0.1, 26.0, 0.5, 13.0)
    (0.05, 13.0, True)
    >>> saturate(0.1, 1.0, 0.5, 13.0)
    (0.1, 1.0, False)
    """
    alpha = max(abs(v) / s_max, abs(omega) / omega_max, 1.0)
    if alpha > 1.0:
        return v / alpha, omega / alpha, True
    return v, omega, False


def rate_limit(target: float, previous: float, max_change: float) -> tuple[float, bool]:
    """Eq. 10 for one wheel: move from ``previous`` towards ``target`` by at most ``max_change``.

    Examples
    --------
    >>> rate_limit(0.5, 0.0, 0.3)
    (0.3, True)
    >>> rate_limit(-0.1, 0.0, 0.3)
    (-0.1, False)
    """
    change = target - previous
    if abs(change) > max_change:
        return previous + math.copysign(max_change, change), True
    return target, False


def apply_limits(
    v: float,
    omega: float,
    prev_right: float,
    prev_left: float,
    s_max: float,
    omega_max: float,
    max_change: float,
    axle_length: float,
    *,
    use_saturation: bool = True,
    use_acceleration: bool = True,
) -> Limited:
    """Eq. 9 then Eq. 10; wheel speeds are wheel-centre speeds [m/s], ``max_change`` = β_max·Ts.

    Examples
    --------
    >>> r = apply_limits(0.5, 0.0, 0.0, 0.0, 0.5, 13.0, 0.3, 0.1)   # from rest, β·Ts = 0.3 m/s
    >>> round(r.v, 12), r.omega, r.accel_limited
    (0.3, 0.0, True)
    """
    saturated = False
    if use_saturation:
        v, omega, saturated = saturate(v, omega, s_max, omega_max)
    half = 0.5 * omega * axle_length
    s_right, s_left = v + half, v - half
    accel = False
    if use_acceleration:
        s_right, lim_r = rate_limit(s_right, prev_right, max_change)
        s_left, lim_l = rate_limit(s_left, prev_left, max_change)
        if lim_r or lim_l:
            accel = True
            v = 0.5 * (s_right + s_left)
            omega = (s_right - s_left) / axle_length
    return Limited(v, omega, s_right, s_left, saturated, accel)
