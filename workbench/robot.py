"""Differential-drive robot: parameters, limits and wheel/body speed conversions (paper Eqs. 5, 7, 8).

Symbols: the paper's S (our ``v``, forward speed [m/s]), Ω (our ``omega``, turn rate [rad/s]),
κ (``wheel_radius`` [m]), D (``axle_length`` [m]), ϖ_max (``max_wheel_speed`` [rad/s]) and
β_max (``max_wheel_acceleration``, of the wheel centre [m/s²]).
"""

from __future__ import annotations

from dataclasses import dataclass

from pydantic import Field

from workbench.bounds import positive
from workbench.files import Definition


class RobotParams(Definition):
    """Robot geometry and actuator limits.

    Every field is bounded (docs/limits.md), so S_max and Ω_max are always finite and positive.
    The defaults are the paper's section 6 robot: S_max = 0.5 m/s, Ω_max = 13 rad/s,
    β_max = 3 m/s². The paper gives only S_max and Ω_max; with κ = 0.02 m (our choice; κ does not
    change the kinematics) Eq. 7 gives ϖ_max = 25 rad/s and Eq. 8 gives D = 2·ϖ_max·κ/Ω_max = 1/13 m.

    Examples
    --------
    >>> r = RobotParams()
    >>> round(r.s_max, 12), round(r.omega_max, 12)
    (0.5, 13.0)
    """

    wheel_radius: positive(1e-3, 5.0) = Field(0.02, description="κ, wheel radius [m] (1 mm … 5 m)")  # type: ignore[valid-type]
    axle_length: positive(1e-3, 50.0) = Field(1.0 / 13.0, description="D, distance between the wheels [m] (1 mm … 50 m)")  # type: ignore[valid-type]
    max_wheel_speed: positive(1e-2, 1e4) = Field(25.0, description="ϖ_max, wheel angular speed limit [rad/s] (0.01 … 10⁴)")  # type: ignore[valid-type]
    max_wheel_acceleration: positive(1e-3, 1e3) = Field(  # type: ignore[valid-type]
        3.0, description="β_max, wheel-centre acceleration limit [m/s²] (0.001 … 1000)")

    @property
    def s_max(self) -> float:
        """S_max = ϖ_max·κ (Eq. 7) [m/s]."""
        return self.max_wheel_speed * self.wheel_radius

    @property
    def omega_max(self) -> float:
        """Ω_max = 2·ϖ_max·κ/D (Eq. 8) [rad/s]."""
        return 2.0 * self.max_wheel_speed * self.wheel_radius / self.axle_length


@dataclass(frozen=True, slots=True)
class Pose:
    """Robot pose: position [m] and heading θ (the paper's ϑ) [rad]."""

    x: float
    y: float
    theta: float


def wheels_from_body(v: float, omega: float, axle_length: float) -> tuple[float, float]:
    """Wheel-centre speeds (S_R, S_L) [m/s] from body speeds (Eq. 5: S_R,L = S ± Ω·D/2).

    Examples
    --------
    >>> wheels_from_body(0.5, 2.0, 0.1)
    (0.6, 0.4)
    """
    half = 0.5 * omega * axle_length
    return v + half, v - half


def body_from_wheels(s_right: float, s_left: float, axle_length: float) -> tuple[float, float]:
    """Body speeds (v [m/s], ω [rad/s]) from wheel-centre speeds (inverse of Eq. 5).

    Examples
    --------
    >>> body_from_wheels(0.75, 0.25, 0.5)
    (0.5, 1.0)
    """
    return 0.5 * (s_right + s_left), (s_right - s_left) / axle_length
