"""Tracking errors: robot-frame rotation (Eq. 11), wrapping of e3, range and four-quadrant heading error."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from workbench.tracking import tracking_error, tracking_errors, wrap, wrap_array

PI = math.pi


@pytest.mark.parametrize("pose, ref, expected", [
    # robot at origin facing +x, reference 1 m ahead: e1 = 1
    ((0, 0, 0), (1, 0, 0), (1, 0, 0, 1, 0)),
    # facing +y, reference at +x is to the robot's right: e2 = -1
    ((0, 0, PI / 2), (1, 0, PI / 2), (0, -1, 0, 1, -PI / 2)),
    # reference behind the robot: heading error π (tan⁻¹(e2/e1) would say 0)
    ((0, 0, 0), (-2, 0, 0), (-2, 0, 0, 2, PI)),
    # behind and to the left: third quadrant is kept by atan2
    ((1, 1, 0), (0, 2, 0), (-1, 1, 0, math.sqrt(2), 3 * PI / 4)),
    # heading error wraps: θ_r − θ = 3π/2 → −π/2
    ((0, 0, -PI / 2), (0, 0, PI), (0, 0, -PI / 2, 0, 0)),
])
def test_error_frame_rotation_and_wrapping(pose, ref, expected):
    assert tuple(tracking_error(*pose, *ref)) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("angle, wrapped", [
    (0.0, 0.0), (PI, PI), (-PI, PI), (3 * PI, PI), (2 * PI + 0.1, 0.1), (-3 * PI / 2, PI / 2),
    (-3.0, -3.0), (-2.5, -2.5), (-PI + 0.5, -PI + 0.5), (-PI + 1e-9, -PI + 1e-9), (0.7, 0.7), (-0.7, -0.7),
    (PI + 0.2, -PI + 0.2), (-PI - 0.2, PI - 0.2), (-7.0, -7.0 + 2 * PI), (100.0, 100.0 - 32 * PI)])
def test_wrap_to_half_open_interval(angle, wrapped):
    assert wrap(angle) == pytest.approx(wrapped, abs=1e-12)
    assert wrap_array(np.array([angle]))[0] == pytest.approx(wrapped, abs=1e-12)


@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_lands_in_the_half_open_interval_a_whole_number_of_turns_away(angle):
    """wrap(a) ∈ (−π, π] and (a − wrap(a))/2π is an integer (to rounding of |a|)."""
    w = wrap(angle)
    assert -PI < w <= PI
    turns = (angle - w) / (2 * PI)
    assert turns == pytest.approx(round(turns), abs=1e-12 * max(1.0, abs(angle)))
    assert wrap_array(np.array([angle]))[0] == pytest.approx(w, abs=1e-12 * max(1.0, abs(angle)))


def test_wrap_array_computes_in_double_precision_whatever_it_is_given():
    """float32 or integer input is wrapped in float64 (NumPy would otherwise keep float32)."""
    angles = np.array([-3.0, 0.5, 4.0, 7.0])
    expected = [wrap(float(a)) for a in angles.astype(np.float32)]
    out = wrap_array(angles.astype(np.float32))
    assert out.dtype == np.float64 and out.tolist() == pytest.approx(expected, abs=1e-15)
    assert wrap_array(np.array([4, -4])).tolist() == pytest.approx([4 - 2 * PI, -4 + 2 * PI], abs=1e-15)


def test_range_error_is_the_euclidean_distance():
    e = tracking_error(0.3, -0.2, 1.234, 1.1, 0.8, 0.0)
    assert e.range_error == pytest.approx(math.hypot(0.8, 1.0))


def test_array_errors_equal_the_scalar_ones_in_double_precision():
    """tracking_errors() on arrays (float32 ones too: computed in float64) is tracking_error() per pose."""
    rng = np.random.default_rng(2)
    poses = rng.uniform(-3, 3, (6, 50)).astype(np.float32)
    got = tracking_errors(*poses)
    for i in range(50):
        one = tracking_error(*(float(p[i]) for p in poses))
        assert [got[k][i] for k in one._fields] == pytest.approx(list(one), abs=1e-14)
