"""Reference trajectories: analytic signals (Eqs. 16–18), Eq. 30's cusps, direction modes, CSV input."""

import math

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.trajectory import (TRAJECTORIES, Circle, CsvTrajectory, Figure8, Line, PaperEq30,
                                  reference_signals, sample)


def test_registry_has_the_required_trajectories():
    assert {"paper_eq30", "figure8", "circle", "line", "csv"} <= set(TRAJECTORIES)


def test_paper_eq30_is_the_printed_formula_and_a_parabola():
    """x = 1.1 + 0.7 sin(0.209t), y = 0.9 + 0.7 cos(0.4189t); y ≈ 1.6 − 1.4((x−1.1)/0.7)²."""
    t = np.linspace(0, 30, 301)
    x, y, *_ = reference_signals(PaperEq30(name="paper_eq30"), t)
    assert x == pytest.approx(1.1 + 0.7 * np.sin(0.209 * t))
    assert y == pytest.approx(0.9 + 0.7 * np.cos(0.4189 * t))
    # the parabola holds up to the rounding of 0.209 ≈ 2π/30 and 0.4189 ≈ 4π/30
    assert np.max(np.abs(y - (1.6 - 1.4 * ((x - 1.1) / 0.7) ** 2))) < 0.02


@pytest.mark.parametrize("ts", [0.1, 0.01, 0.001])
def test_eq30_reverse_mode_is_finite_continuous_and_reverses_at_the_cusps(ts):
    r = sample(PaperEq30(name="paper_eq30"), ts, int(round(30 / ts)) + 1, lookahead=0)
    assert np.isfinite(r.theta).all() and np.isfinite(r.v).all() and np.isfinite(r.omega).all()
    assert np.max(np.abs(r.omega)) < 13.0                       # bounded by Omega_max
    # no π jump: continuous heading. The largest honest change is the ≈ 0.29 rad kink at a cusp
    # (0.209 and 0.4189 are not exactly 2π/30 and 4π/30, so the path turns back at a small angle
    # instead of retracing itself); a jump would be ≥ π − 0.29 ≈ 2.85 rad. 0.35 separates the two.
    assert np.max(np.abs(np.diff(r.theta))) < 0.35
    # speed changes sign at each cusp (7.5 s and 22.5 s) and nowhere else
    sign_changes = r.t[1:][np.diff(np.sign(np.where(np.abs(r.v) < 1e-12, 0, r.v))) != 0]
    cusps = sorted({round(float(t) / 7.5) for t in sign_changes})
    assert cusps == [1, 3]


def test_eq30_forward_mode_keeps_speed_positive_and_jumps_the_heading():
    tr = PaperEq30(name="paper_eq30", direction="forward")
    r = sample(tr, 0.1, 301, lookahead=0)
    assert (r.v >= 0).all()
    jumps = np.abs(np.diff(r.theta))
    assert np.sum(jumps > 2.5) == 2                              # one π jump per cusp
    # a jump is π less the cusp's kink (≤ 0.29 rad, see the reverse-mode test) and less one
    # sample's turn (|ω_r|·Ts ≤ 0.12 rad): within 0.41 of π; measured 0.04 and 0.11
    assert np.abs(jumps[jumps > 2.5] - np.pi).max() < 0.41


def test_figure8_signals_match_the_analytic_derivatives():
    t = np.linspace(0, 30, 3001)
    x, y, th, v, om = reference_signals(Figure8(name="figure8"), t)
    w = 2 * np.pi / 30
    dx, dy = 0.7 * w * np.cos(w * t), 1.4 * w * np.cos(2 * w * t)
    ddx, ddy = -0.7 * w * w * np.sin(w * t), -2.8 * w * w * np.sin(2 * w * t)
    assert v == pytest.approx(np.hypot(dx, dy))                  # never stops: v > 0 throughout
    assert om == pytest.approx((dx * ddy - dy * ddx) / (dx ** 2 + dy ** 2))
    assert np.cos(th) == pytest.approx(dx / v, abs=1e-12)


def test_circle_has_constant_speed_and_turn_rate_v_over_r():
    r = sample(Circle(name="circle", radius=0.5, speed=0.2), 0.1, 100)
    assert r.v == pytest.approx(np.full(len(r), 0.2))
    assert r.omega == pytest.approx(np.full(len(r), 0.4))
    assert np.hypot(r.x, r.y) == pytest.approx(np.full(len(r), 0.5))


def test_line_at_rest_holds_its_heading():
    r = sample(Line(name="line", heading=0.7, speed=0.0), 0.1, 10)
    assert r.theta == pytest.approx(np.full(len(r), 0.7))
    assert (r.v == 0).all() and (r.omega == 0).all()


@pytest.mark.parametrize("radius, speed, ts", [(0.05, 0.4, 0.2), (0.05, 0.4, 0.3), (0.03, 0.39, 0.1), (0.05, -0.4, 0.25)])
def test_fast_turns_are_not_mistaken_for_cusps(radius, speed, ts):
    """ω·Ts up to 3.9 rad per sample: S_r keeps its sign and θ_r advances by ω·Ts each sample."""
    w = speed / radius
    r = sample(Circle(name="circle", radius=radius, speed=speed), ts, 40, lookahead=0)
    assert r.v == pytest.approx(np.full(len(r), abs(speed)))
    assert np.diff(r.theta) == pytest.approx(np.full(len(r) - 1, w * ts))


def _csv(tmp_path, rows, header="t,x,y"):
    p = tmp_path / "traj.csv"
    p.write_text(header + "\n" + "\n".join(",".join(f"{v:.10g}" for v in row) for row in rows) + "\n")
    return p


def test_csv_trajectory_of_a_sampled_circle_recovers_speed_and_turn_rate(tmp_path):
    t = np.arange(0, 20.01, 0.05)
    a = 0.4 * t
    _csv(tmp_path, np.c_[t, 0.5 * np.cos(a), 0.5 * np.sin(a)])
    tr = CsvTrajectory(name="csv", path="traj.csv", smoothing=1e-9).bind(tmp_path, "s.toml")
    r = sample(tr, 0.1, 150, lookahead=0)
    inner = slice(10, 140)                                        # away from the spline's free ends
    assert r.v[inner] == pytest.approx(np.full(130, 0.2), abs=2e-3)
    assert r.omega[inner] == pytest.approx(np.full(130, 0.4), abs=5e-3)


@pytest.mark.parametrize("rows, header, message", [
    ([[0, 0, 0], [1, 1, 1], [2, 2, 2]], "t,x,y", "too few points: 3"),
    ([[0, 0, 0], [1, 1, 1], [1, 2, 2], [3, 3, 3], [4, 4, 4]], "t,x,y", "line 4: time must increase strictly"),
    ([[0, 0, 0]] * 6, "time,x,y", "header must be exactly: t,x,y"),
])
def test_csv_trajectory_bad_input_is_located(tmp_path, rows, header, message):
    _csv(tmp_path, rows, header)
    with pytest.raises(InputError, match=message):
        CsvTrajectory(name="csv", path="traj.csv").bind(tmp_path, "s.toml")


def test_line_off_the_origin_by_hand():
    """start (0.3, −0.2), heading 0.7 rad, 0.25 m/s: x = 0.3 + 0.25 cos(0.7) t, y = −0.2 + 0.25 sin(0.7) t."""
    r = sample(Line(name="line", start=[0.3, -0.2], heading=0.7, speed=0.25), 0.1, 20, lookahead=0)
    assert r.x == pytest.approx(0.3 + 0.25 * math.cos(0.7) * r.t, abs=1e-15)
    assert r.y == pytest.approx(-0.2 + 0.25 * math.sin(0.7) * r.t, abs=1e-15)
    assert r.v == pytest.approx(np.full(20, 0.25)) and r.theta == pytest.approx(np.full(20, 0.7)) and (r.omega == 0).all()


@pytest.mark.parametrize("speed", [0.2, -0.2])
def test_circle_off_the_origin_by_hand(speed):
    """centre (0.4, −0.3), r = 0.5, start angle 1: x = 0.4 + 0.5 cos(1 + ωt), y = −0.3 + 0.5 sin(1 + ωt)
    with ω = speed/r; the heading is the tangent, 1 + ωt ± π/2."""
    r = sample(Circle(name="circle", center=[0.4, -0.3], radius=0.5, speed=speed, start_angle=1.0), 0.1, 30, lookahead=0)
    w = speed / 0.5
    a = 1.0 + w * r.t
    assert r.x == pytest.approx(0.4 + 0.5 * np.cos(a), abs=1e-12)
    assert r.y == pytest.approx(-0.3 + 0.5 * np.sin(a), abs=1e-12)
    assert r.omega == pytest.approx(np.full(30, w)) and r.v == pytest.approx(np.full(30, 0.2))
    assert np.cos(r.theta) == pytest.approx(np.cos(a + math.copysign(math.pi / 2, speed)), abs=1e-12)


def test_a_circle_at_rest_faces_along_its_tangent_at_the_start():
    r = sample(Circle(name="circle", radius=0.5, speed=0.0, start_angle=0.3), 0.1, 5, lookahead=0)
    assert r.theta == pytest.approx(np.full(5, 0.3 + math.pi / 2)) and (r.v == 0).all()


def test_figure8_off_its_default_centre_by_hand():
    """centre (−1, 2), amplitudes (0.5, 0.3), period 20 s: x = −1 + 0.5 sin(2πt/20), y = 2 + 0.3 sin(4πt/20)."""
    t = np.linspace(0, 20, 201)
    x, y, *_ = reference_signals(Figure8(name="figure8", center=[-1.0, 2.0], amplitude=[0.5, 0.3], period=20.0), t)
    assert x == pytest.approx(-1.0 + 0.5 * np.sin(2 * np.pi * t / 20), abs=1e-15)
    assert y == pytest.approx(2.0 + 0.3 * np.sin(4 * np.pi * t / 20), abs=1e-15)


def test_eq30_speed_is_the_derivative_of_the_printed_formula():
    """|S_r| = √(ẋ² + ẏ²), ẋ = 0.7·0.209 cos(0.209t), ẏ = −0.7·0.4189 sin(0.4189t) (Eq. 16),
    wherever the reference moves (at the two cusp samples it is below stop_speed, a stop)."""
    t = np.linspace(0, 30, 301)
    *_, v, _ = reference_signals(PaperEq30(name="paper_eq30"), t)
    speed = np.hypot(0.7 * 0.209 * np.cos(0.209 * t), 0.7 * 0.4189 * np.sin(0.4189 * t))
    moving = speed >= 5e-3
    assert moving.sum() == 299 and np.abs(v[moving]) == pytest.approx(speed[moving], abs=1e-12)


def test_stop_speed_separates_moving_from_stopped():
    """On a circle of radius 0.5 m: at exactly stop_speed the reference moves (Ω_r = S_r/r by
    Eq. 18); just below it counts as stopped (Ω_r = 0, module docstring). 1e-5 m/s against a
    stop_speed of 1e-6 moves: the comparison is of speeds (squared on both sides)."""
    def omega(speed, stop):
        return sample(Circle(name="circle", radius=0.5, speed=speed, stop_speed=stop), 0.1, 3, lookahead=0).omega

    assert omega(5e-3, 5e-3) == pytest.approx(np.full(3, 1e-2)) and (omega(4.9e-3, 5e-3) == 0).all()
    assert omega(1e-5, 1e-6) == pytest.approx(np.full(3, 2e-5))


def test_reference_points_are_the_samples():
    """Reference.point(k) is sample k of every signal, as Python floats."""
    r = sample(Circle(name="circle", radius=0.5, speed=0.2), 0.1, 12, lookahead=0)
    assert r.ts == 0.1 and len(r) == 12
    for k in (0, 5, 11):
        p = r.point(k)
        assert tuple(p) == (k, r.t[k], r.x[k], r.y[k], r.theta[k], r.v[k], r.omega[k])
        assert all(type(v) is float for v in tuple(p)[1:])


def test_a_csv_trajectory_holds_its_last_point_after_its_end(tmp_path):
    """Past the file's last time the reference stays at its last point with zero speed (positions
    are held, not zeroed); at exactly the last time it still moves."""
    t = np.arange(0, 4.01, 0.1)
    _csv(tmp_path, np.c_[t, 1.0 + 0.2 * t, 0.5 + 0.0 * t])
    tr = CsvTrajectory(name="csv", path="traj.csv", smoothing=1e-9).bind(tmp_path, "s.toml")
    x, y, _, v, _ = reference_signals(tr, np.array([2.0, 4.0, 4.5, 6.0]))
    assert x == pytest.approx([1.4, 1.8, 1.8, 1.8], abs=1e-6) and y == pytest.approx([0.5] * 4, abs=1e-6)
    assert v[:2] == pytest.approx([0.2, 0.2], abs=1e-3) and (v[2:] == 0).all()
