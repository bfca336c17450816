"""Kinematics: the exact arc integrator against the closed-form circle; Euler and RK4 converge to it."""

import math

import pytest

from workbench.kinematics import INTEGRATORS, arc, euler, rk4, unicycle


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


@pytest.mark.parametrize("x0, y0, theta0, v, ts", [
    (1.0, 2.0, 0.5, 0.4, 0.1), (-0.3, 0.7, 2.0, 0.25, 0.2), (0.0, 0.0, -2.5, -0.3, 0.1),
    (2.0, -1.0, -1.0, 0.5, 1.5), (0.5, 0.5, math.pi, 0.1, 0.033), (0.0, 0.0, 7.0, 0.2, 0.1)])
@pytest.mark.parametrize("omega", [0.0, -0.0])
def test_arc_is_the_straight_line_when_omega_is_zero(x0, y0, theta0, v, ts, omega):
    """ω = 0 (either sign): the straight line x + v·Ts·cos θ, y + v·Ts·sin θ, heading unchanged, to
    the last bit (the branch multiplies by exactly 1 and 0), in every quadrant and backwards."""
    d = v * ts
    assert arc(x0, y0, theta0, v, omega, ts) == (x0 + d * math.cos(theta0), y0 + d * math.sin(theta0), theta0)


@pytest.mark.parametrize("omega", [5e-324, -5e-324, 1e-300, 1e-200])
def test_arc_is_continuous_at_omega_zero(omega):
    """The tiniest nonzero turns take the other branch and land where ω = 0 does (a few ulps)."""
    straight = arc(0.3, -0.2, 1.1, 0.4, 0.0, 0.1)
    assert arc(0.3, -0.2, 1.1, 0.4, omega, 0.1) == pytest.approx(straight, rel=1e-15, abs=1e-300)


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


def test_unicycle_and_euler_by_hand_off_the_axes():
    """θ = π/3, v = 0.5, ω = −2: ẋ = 0.5·cos(π/3) = 0.25, ẏ = 0.5·sin(π/3); one Euler step of 0.2 s."""
    assert unicycle(0.0, (1.0, 2.0, math.pi / 3), (0.5, -2.0)) == pytest.approx((0.25, 0.25 * math.sqrt(3), -2.0), abs=1e-15)
    assert euler(1.0, 2.0, math.pi / 3, 0.5, -2.0, 0.2) == pytest.approx(
        (1.0 + 0.2 * 0.25, 2.0 + 0.2 * 0.25 * math.sqrt(3), math.pi / 3 - 0.4), abs=1e-15)


@pytest.mark.parametrize("theta0, v, omega, ts", [(0.0, 0.5, 3.0, 0.1), (2.2, -0.3, -7.0, 0.05), (-1.0, 0.2, 0.0, 0.3)])
def test_rk4_is_the_classical_scheme_on_eq6(theta0, v, omega, ts):
    """A textbook RK4 step of f = unicycle (k1 … k4 on the whole state), written here from scratch."""
    x = (0.4, -0.1, theta0)
    f = lambda s: unicycle(0.0, s, (v, omega))  # noqa: E731
    k1 = f(x)
    k2 = f(tuple(a + 0.5 * ts * b for a, b in zip(x, k1)))
    k3 = f(tuple(a + 0.5 * ts * b for a, b in zip(x, k2)))
    k4 = f(tuple(a + ts * b for a, b in zip(x, k3)))
    expected = tuple(a + ts / 6.0 * (p + 2 * q + 2 * r + s) for a, p, q, r, s in zip(x, k1, k2, k3, k4))
    assert rk4(*x, v, omega, ts) == pytest.approx(expected, abs=1e-15)
