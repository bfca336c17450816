"""Tracking errors: robot-frame rotation (Eq. 11), wrapping of e3, range and four-quadrant heading error."""

import math

import numpy as np
import pytest

from workbench.tracking import tracking_error, wrap, wrap_array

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


@pytest.mark.parametrize("angle, wrapped", [(0.0, 0.0), (PI, PI), (-PI, PI), (3 * PI, PI), (2 * PI + 0.1, 0.1), (-3 * PI / 2, PI / 2)])
def test_wrap_to_half_open_interval(angle, wrapped):
    assert wrap(angle) == pytest.approx(wrapped, abs=1e-12)
    assert wrap_array(np.array([angle]))[0] == pytest.approx(wrapped, abs=1e-12)


def test_range_error_is_the_euclidean_distance():
    e = tracking_error(0.3, -0.2, 1.234, 1.1, 0.8, 0.0)
    assert e.range_error == pytest.approx(math.hypot(0.8, 1.0))
