"""Tracking errors in the robot frame (paper Eqs. 11–14).

- e1, e2: the position error rotated into the robot frame (Eq. 11/12: ε₁, ε₂) [m];
- e3 = θ_r − θ wrapped to (−π, π] (ε₃) [rad];
- range error ε_b = √(e1² + e2²) (Eq. 13) [m], the distance to the reference point;
- heading error ε_ϑ = atan2(e2, e1) (Eq. 14) [rad], the bearing of the reference point seen from
  the robot. The paper prints tan⁻¹(e2/e1), which cannot tell a point behind the robot from one in
  front (it folds the bearing into (−π/2, π/2)); we use the four-quadrant atan2.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap(angle: float) -> float:
    """Wrap an angle to (−π, π].

    Examples
    --------
    >>> wrap(3 * math.pi / 2) == -math.pi / 2, wrap(-math.pi) == math.pi, wrap(math.pi) == math.pi
    (True, True, True)
    """
    a = math.fmod(angle + math.pi, TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - math.pi


def wrap_array(angle: np.ndarray) -> np.ndarray:
    """Vectorised :func:`wrap` (to (−π, π])."""
    a = np.mod(np.asarray(angle, dtype=float) + np.pi, TWO_PI)
    a = np.where(a <= 0.0, a + TWO_PI, a)
    return a - np.pi


class TrackingError(NamedTuple):
    """e1, e2 [m], e3 [rad], range error [m], heading error [rad]."""

    e1: float
    e2: float
    e3: float
    range_error: float
    heading_error: float


def tracking_error(x: float, y: float, theta: float, x_ref: float, y_ref: float, theta_ref: float) -> TrackingError:
    """Errors of pose (x, y, θ) against the reference pose (Eqs. 11–14).

    Examples
    --------
    >>> e = tracking_error(0.0, 0.0, math.pi / 2, 1.0, 0.0, math.pi / 2)   # reference to the robot's right
    >>> [round(v, 12) for v in e]
    [0.0, -1.0, 0.0, 1.0, -1.570796326795]
    """
    dx, dy = x_ref - x, y_ref - y
    c, s = math.cos(theta), math.sin(theta)
    e1 = c * dx + s * dy
    e2 = -s * dx + c * dy
    return TrackingError(e1, e2, wrap(theta_ref - theta), math.hypot(e1, e2), math.atan2(e2, e1))


def tracking_errors(x: np.ndarray, y: np.ndarray, theta: np.ndarray, x_ref: np.ndarray, y_ref: np.ndarray,
                    theta_ref: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`tracking_error` for arrays of poses: ``e1, e2, e3, range_error, heading_error``.

    Examples
    --------
    >>> e = tracking_errors(np.zeros(2), np.zeros(2), np.array([0.0, -math.pi / 2]),
    ...                     np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, math.pi]))
    >>> [e[k].round(12).tolist() for k in ("e1", "e2", "e3", "range_error", "heading_error")]
    [[1.0, -1.0], [0.0, 0.0], [0.0, -1.570796326795], [1.0, 1.0], [0.0, 3.14159265359]]
    """
    x, y, theta, x_ref, y_ref, theta_ref = np.asarray((x, y, theta, x_ref, y_ref, theta_ref), dtype=float)
    dx, dy = x_ref - x, y_ref - y
    c, s = np.cos(theta), np.sin(theta)
    e1, e2 = c * dx + s * dy, -s * dx + c * dy
    return {"e1": e1, "e2": e2, "e3": wrap_array(theta_ref - theta),
            "range_error": np.hypot(e1, e2), "heading_error": np.arctan2(e2, e1)}
