"""Kinematics: the exact arc integrator against the closed-form circle; Euler and RK4 converge to it."""

import math

import pytest

from workbench.kinematics import INTEGRATORS, arc, euler, rk4


@pytest.mark.parametrize("v, omega, theta0, ts", [
    (0.5, 1.0, 0.0, 0.1), (0.3, -2.0, 1.0, 0.25), (-0.2, 0.7, -2.5, 1.3), (0.4, 13.0, 0.3, 0.1)])
def test_arc_equals_closed_form_circle(v, omega, theta0, ts):
    """Constant (v, ω) from (x0, y0, θ0) is the circle about the centre at distance v/ω on the left."""
    x0, y0 = 0.3, -0.4
    r = v / omega
    cx, cy = x0 - r * math.sin(theta0), y0 + r * math.cos(theta0)
    th = theta0 + omega * ts
    expected = (cx + r * math.sin(th), cy - r * math.cos(th), th)
    got = arc(x0, y0, theta0, v, omega, ts)
    assert got == pytest.approx(expected, abs=1e-14)


def test_arc_is_exact_on_a_straight_line():
    """ω = 0: the straight line, exactly."""
    x, y, th = arc(1.0, 2.0, 0.5, 0.4, 0.0, 0.1)
    assert (x, y, th) == pytest.approx((1.0 + 0.04 * math.cos(0.5), 2.0 + 0.04 * math.sin(0.5), 0.5), abs=1e-15)


@pytest.mark.parametrize("dth", [1e-12, 0.999e-6, 1.001e-6, 1e-3])
def test_arc_is_accurate_for_tiny_and_small_turns(dth):
    """For tiny and small turns the step equals the series of the exact circle: no 1 − cos cancellation."""
    ts, v = 0.1, 0.4
    omega = dth / ts
    x, y, _ = arc(0.0, 0.0, 0.0, v, omega, ts)
    # exact: x = r sin(dth), y = r (1 - cos dth) with r = v/omega, by series to O(dth^5)
    r = v / omega
    ex = r * (dth - dth ** 3 / 6 + dth ** 5 / 120)
    ey = r * (dth ** 2 / 2 - dth ** 4 / 24)
    assert x == pytest.approx(ex, rel=1e-13) and y == pytest.approx(ey, rel=1e-12)


def test_euler_and_rk4_converge_to_the_arc_at_their_orders():
    """Halving ts cuts Euler's one-step error ~4x (local O(h²)) and RK4's ~32x (local O(h⁵))."""
    def err(f, ts):
        a = arc(0.0, 0.0, 0.2, 0.5, 3.0, ts)
        b = f(0.0, 0.0, 0.2, 0.5, 3.0, ts)
        return math.hypot(a[0] - b[0], a[1] - b[1])

    assert 3.5 < err(euler, 0.1) / err(euler, 0.05) < 4.5
    assert 25 < err(rk4, 0.1) / err(rk4, 0.05) < 40
    assert set(INTEGRATORS) == {"arc", "euler", "rk4"}
