"""Trajectory edges against independent truth: closed forms (a Lissajous figure-eight that never
stops, a circle), SciPy's natural cubic spline and the least-squares line for the two ends of the
smoothing penalty, the documented limits at and past their edges, and every message word for word.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import BSpline, CubicSpline

import workbench.smoothing
from workbench import trajectory
from tests.test_trajectory_csv import problems, write
from workbench.errors import InputError
from workbench.trajectory import Circle, CsvTrajectory, Figure8, read_points, reference_signals


@pytest.mark.parametrize("period, ts", [(1.0, 0.1), (2.0, 0.2)])
def test_a_figure_eight_turning_two_radians_a_sample_has_no_cusp(period: float, ts: float) -> None:
    """x = sin(2πt/T), y = sin(4πt/T) never stops (ẋ = 0 only where cos(4πt/T) = −1), so Eq. 17 needs
    no "+ iπ": S_r = +√(ẋ² + ẏ²) and ϑ_r ≡ atan2(ẏ, ẋ) (mod 2π) at every sample. Sampled ten times a
    period its heading turns by up to 2.03 rad between samples, more than π/2: only the trapezoid of
    the turn rate *between the two samples* (Ω_k + Ω_k+1)/2·Ts tells that from a cusp."""
    f8 = Figure8(name="figure8", period=period)
    t = np.arange(400) * ts
    _, _, theta, v, _ = reference_signals(f8, t)
    w = 2 * math.pi / period
    dx, dy = 0.7 * w * np.cos(w * t), 0.7 * 2 * w * np.cos(2 * w * t)
    assert np.abs(np.diff(np.unwrap(np.arctan2(dy, dx)))).max() > 2.0          # the turns this test is about
    np.testing.assert_allclose(v, np.hypot(dx, dy), rtol=1e-12)
    assert np.abs(np.angle(np.exp(1j * (theta - np.arctan2(dy, dx))))).max() < 1e-12


def test_single_precision_times_give_the_double_precision_reference() -> None:
    """A circle of radius 2 at 0.5 m/s sampled at float32 times: the reference at those times (each
    float32 value exactly as a double) is the closed form x = 2cos(t/4), y = 2sin(t/4), to double
    precision (a float32 evaluation is off by ~1e-7)."""
    t32 = (np.arange(2000) * 0.05).astype(np.float32)
    t = t32.astype(np.float64)
    x, y, theta, v, omega = reference_signals(Circle(name="circle", radius=2.0, speed=0.5), t32)
    np.testing.assert_allclose(x, 2 * np.cos(t / 4), rtol=0, atol=1e-12)
    np.testing.assert_allclose(y, 2 * np.sin(t / 4), rtol=0, atol=1e-12)
    np.testing.assert_allclose(theta, t / 4 + math.pi / 2, rtol=0, atol=1e-11)
    np.testing.assert_allclose(v, 0.5, rtol=1e-14)
    np.testing.assert_allclose(omega, 0.25, rtol=1e-14)


def test_integer_times_with_decimal_positions_are_numbers_not_records(tmp_path) -> None:
    # a reader that guesses a type per column would make (int, float, float) records of these rows
    path = write(tmp_path, "t,x,y\n0,0.5,1.25\n1,1.5,2\n2,2.5,3.75\n3,3.5,4\n4,4.5,5.5\n")
    arr = read_points(path, "s", "w")
    assert arr.dtype == np.float64 and arr.shape == (5, 3)
    assert arr.tolist() == [[0, 0.5, 1.25], [1, 1.5, 2], [2, 2.5, 3.75], [3, 3.5, 4], [4, 4.5, 5.5]]


def test_time_is_refused_just_past_its_bound_of_1e10_seconds(tmp_path) -> None:
    # docs/limits.md: |t| ≤ 1e10 s. 1e10 itself is read; 1e10 + 0.5 (a double: the spacing there is 2e-6) is not
    rows = "".join(f"{k},0,0\n" for k in range(4))
    assert read_points(write(tmp_path, "t,x,y\n" + rows + "10000000000,0,0\n"), "s", "w")[-1, 0] == 1e10
    assert problems(write(tmp_path, "t,x,y\n" + rows + "10000000000.5,0,0\n")) == [
        f"{tmp_path / 'traj.csv'}: line 6: t beyond ±1e+10 is refused (docs/limits.md)"]


def test_only_lines_longer_than_200_characters_are_named(tmp_path) -> None:
    exactly = "0," + "0" * 196 + ",0"              # 200 characters: allowed
    longer = "1," + "0" * 197 + ",0"               # 201
    assert (len(exactly), len(longer)) == (200, 201)
    assert problems(write(tmp_path, f"t,x,y\n{exactly}\n{longer}\n{exactly}\n")) == [
        f"{tmp_path / 'traj.csv'}: line 3: longer than 200 characters (a row is t,x,y)"]


def test_lines_that_parse_one_by_one_but_not_together_are_one_unlocated_problem(tmp_path) -> None:
    # the last resort of the line-by-line check: no line to blame, so the file is named alone
    path = tmp_path / "traj.csv"
    assert trajectory._bad_lines(path, ["t,x,y", "0,0,0", "", "1,1,1"]) == [
        trajectory.Problem(str(path), "", "not a CSV of t,x,y rows")]


def test_a_data_row_past_the_file_has_no_line() -> None:
    # rows count the non-blank lines after the header: line 2 is row 0, line 4 row 1, nothing is row 2
    lines = ["t,x,y", "0,0,0", " ", "1,1,1"]
    assert [trajectory._line(lines, r) for r in (0, 1, 2)] == ["line 2", "line 4", ""]


def test_a_missing_file_is_located_at_the_scenarios_trajectory_path(tmp_path) -> None:
    with pytest.raises(InputError) as info:
        CsvTrajectory(name="csv", path="none.csv").bind(tmp_path, "scen.toml")
    assert [str(p) for p in info.value.problems] == [f"scen.toml: trajectory.path: '{tmp_path / 'none.csv'}': file not found"]


def _wiggly(tmp_path):
    t = np.arange(0, 10.01, 0.5)
    x, y = np.sin(t) + 0.05 * np.cos(7 * t), 0.1 * t ** 2
    write(tmp_path, "t,x,y\n" + "".join(f"{a:.17g},{b:.17g},{c:.17g}\n" for a, b, c in zip(t, x, y)))
    return t, x, y


def test_the_smoothing_penalty_given_is_the_one_used(tmp_path) -> None:
    """The two ends of the smoothing-spline criterion Σ(yᵢ − f(tᵢ))² + λ∫f''²: λ = 0 interpolates
    with natural ends, i.e. SciPy's natural ``CubicSpline`` (measured 1.5e-8 apart between the points,
    2e-11 at them; the spline's λ = 0 is λ₀·1e-10, see workbench.smoothing); λ → ∞ leaves only the
    least-squares line (at λ = 1e9 measured 2.6e-5 from ``np.polyfit``; the bound 1e-3 keeps a 40×
    margin and is 1000× below the ≥ 1 that separates the three fits). GCV's choice is neither."""
    t, x, y = _wiggly(tmp_path)
    half = t[:-1] + 0.25
    zero = CsvTrajectory(name="csv", path="traj.csv", smoothing=0.0).bind(tmp_path, "s")
    np.testing.assert_allclose(np.column_stack(zero.derivatives(t)[:2]), np.c_[x, y], rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.column_stack(zero.derivatives(half)[:2]), CubicSpline(t, np.c_[x, y], bc_type="natural")(half),
                               rtol=0, atol=1e-6)
    stiff = CsvTrajectory(name="csv", path="traj.csv", smoothing=1e9).bind(tmp_path, "s")
    px, py = stiff.derivatives(t)[:2]
    np.testing.assert_allclose(px, np.polyval(np.polyfit(t, x, 1), t), rtol=0, atol=1e-3)
    np.testing.assert_allclose(py, np.polyval(np.polyfit(t, y, 1), t), rtol=0, atol=1e-3)
    gcv = CsvTrajectory(name="csv", path="traj.csv").bind(tmp_path, "s")
    assert np.abs(gcv.derivatives(t)[0] - x).max() > 1e-3 and np.abs(gcv.derivatives(t)[0] - px).max() > 0.5


def test_a_fit_that_is_not_finite_is_one_located_line(tmp_path, monkeypatch) -> None:
    # a fault injected after the fit (no point set within the bounds was found to give one): a
    # spline with a NaN coefficient is refused, naming the file, not bound
    _wiggly(tmp_path)
    real = workbench.smoothing.smoothing_spline

    def nan_fit(*args, **kwargs):
        spline, lam = real(*args, **kwargs)
        c = spline.c.copy()
        c[1, 0] = np.nan
        return BSpline(spline.t, c, spline.k, extrapolate=False), lam

    monkeypatch.setattr(workbench.smoothing, "smoothing_spline", nan_fit)
    with pytest.raises(InputError) as info:
        CsvTrajectory(name="csv", path="traj.csv").bind(tmp_path, "s")
    assert [str(p) for p in info.value.problems] == [
        f"{tmp_path / 'traj.csv'}: cannot fit a smoothing spline to these points (not finite)"]


def test_derivatives_before_bind_say_so_in_these_words() -> None:
    with pytest.raises(RuntimeError) as info:
        CsvTrajectory(name="csv", path="traj.csv").derivatives(np.array([0.0]))
    assert str(info.value) == "CsvTrajectory used before bind()"
