"""Actuator limits: Eq. 9 keeps the curvature and respects both bounds; Eq. 10 bounds each wheel's change."""

import math

import pytest
from hypothesis import given, strategies as st

from workbench.limits import apply_limits, rate_limit, saturate

finite = st.floats(-50, 50, allow_nan=False)


@given(finite, finite)
def test_saturation_keeps_curvature_and_respects_both_limits(v, omega):
    vs, ws, _ = saturate(v, omega, 0.5, 13.0)
    assert abs(vs) <= 0.5 + 1e-12 and abs(ws) <= 13.0 + 1e-12
    if abs(v) > 1e-9:
        assert ws / vs == pytest.approx(omega / v, rel=1e-12)
    else:
        assert vs == pytest.approx(v / max(abs(v) / 0.5, abs(omega) / 13.0, 1.0))
    if abs(v) <= 0.5 and abs(omega) <= 13.0:
        assert (vs, ws) == (v, omega)


def test_saturation_hand_calculation():
    """(1.0 m/s, 5 rad/s): α = max(2, 0.385, 1) = 2 → (0.5, 2.5), the paper's case I."""
    assert saturate(1.0, 5.0, 0.5, 13.0) == (0.5, 2.5, True)
    assert saturate(0.25, -26.0, 0.5, 13.0) == (0.125, -13.0, True)


@given(finite, finite, st.floats(-1, 1), st.floats(-1, 1))
def test_acceleration_limit_bounds_every_wheel_change(v, omega, pr, pl):
    ts, beta, axle = 0.1, 3.0, 1 / 13
    r = apply_limits(v, omega, pr, pl, 0.5, 13.0, beta * ts, axle)
    assert abs(r.s_right - pr) <= beta * ts + 1e-12
    assert abs(r.s_left - pl) <= beta * ts + 1e-12
    # the applied body speeds are those of the applied wheel speeds (Eq. 5)
    assert r.v == pytest.approx(0.5 * (r.s_right + r.s_left), abs=1e-12)
    assert r.omega == pytest.approx((r.s_right - r.s_left) / axle, abs=1e-9)


def test_rate_limit_from_rest_takes_several_samples():
    """From rest to 0.5 m/s at 3 m/s² and Ts = 0.1 s: 0.3, then 0.5 (the paper's Eq. 10)."""
    s, lim = rate_limit(0.5, 0.0, 0.3)
    assert (s, lim) == (0.3, True)
    s, lim = rate_limit(0.5, s, 0.3)
    assert s == 0.5 and not lim


def test_rate_limit_at_exactly_the_limit_is_not_limited():
    """A change of exactly β·Ts is allowed as it is and not flagged (Eq. 10 limits changes *above* it)."""
    assert rate_limit(0.25, 0.0, 0.25) == (0.25, False)
    assert rate_limit(-0.5, -0.25, 0.25) == (-0.5, False)


def test_both_limits_are_on_by_default():
    """apply_limits without the switches applies Eq. 9 and Eq. 10: (2 m/s, 0) from rest is first
    cut to S_max = 0.5 (α = 4), then each wheel to β·Ts = 0.3."""
    r = apply_limits(2.0, 0.0, 0.0, 0.0, 0.5, 13.0, 0.3, 0.1)
    assert (r.v, r.omega, r.s_right, r.s_left, r.saturated, r.accel_limited) == (0.3, 0.0, 0.3, 0.3, True, True)
    # Eq. 9 alone: α = max(2/0.5, 40/13, 1) = 4
    s = apply_limits(2.0, 40.0, 0.0, 0.0, 0.5, 13.0, 0.3, 0.1, use_acceleration=False)
    assert (s.v, s.omega, s.saturated, s.accel_limited) == (0.5, 10.0, True, False)


def test_limits_can_be_switched_off():
    r = apply_limits(2.0, 40.0, 0.0, 0.0, 0.5, 13.0, 0.3, 0.1, use_saturation=False, use_acceleration=False)
    assert (r.v, r.omega, r.saturated, r.accel_limited) == (2.0, 40.0, False, False)
    assert math.isclose(r.s_right, 2.0 + 20.0 * 0.1)
