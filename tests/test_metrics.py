"""Metrics against hand calculations on a made-up error signal."""

import numpy as np
import pytest

from workbench.metrics import METRICS, UNITS, compute, settling_time


def _cols():
    e = np.array([1.0, 0.5, 0.2, 0.04, 0.03, 0.02])
    return {"t": np.arange(6) * 0.1, "range_error": e, "limited": np.array([1, 1, 0, 0, 0, 0], bool),
            "compute_time_s": np.array([1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 0.2]),
            "s_right": np.array([0.1, 0.2, 0, 0, 0, 0]), "s_left": np.array([0.1, 0, 0, 0, 0, 0])}


def test_metrics_by_hand():
    m = compute(_cols(), ts=0.1, band=0.05)
    assert m["total_error"] == pytest.approx(1.79)
    assert m["iae"] == pytest.approx(0.179)
    assert m["ise"] == pytest.approx((1 + 0.25 + 0.04 + 0.0016 + 0.0009 + 0.0004) * 0.1)
    assert m["rms_error"] == pytest.approx(np.sqrt((1 + 0.25 + 0.04 + 0.0016 + 0.0009 + 0.0004) / 6))
    assert m["max_error"] == 1.0
    assert m["settling_time"] == pytest.approx(0.3)
    assert m["mean_error_after_transient"] == pytest.approx(0.03)
    assert m["control_effort"] == pytest.approx((0.01 + 0.01 + 0.04) * 0.1)
    assert m["limited_share"] == pytest.approx(2 / 6)
    assert m["compute_time_median_s"] == pytest.approx(3.5e-3)
    assert m["compute_time_max_s"] == 0.2 and m["deadline_misses"] == 1
    assert m["compute_time_total_s"] == pytest.approx(0.215)


def test_never_settling_gives_nan():
    c = _cols()
    c["range_error"] = np.array([1.0, 0.5, 0.2, 0.04, 0.03, 0.2])
    m = compute(c, ts=0.1, band=0.05)
    assert np.isnan(m["settling_time"]) and np.isnan(m["mean_error_after_transient"])


def test_every_metric_has_a_unit():
    assert set(METRICS) == set(UNITS)


def test_settling_time_edges_by_hand():
    """Inside the band includes the band itself; a run inside from its first sample settles at its
    first time (here 0.5 s, not 0); one excursion at 0.6 s settles at the next sample, 0.7 s."""
    t = 0.5 + np.arange(5) * 0.1
    on_band = {"t": t, "range_error": np.array([0.05, 0.05, 0.01, 0.05, 0.0])}
    assert settling_time(on_band, 0.05) == 0.5
    one = {"t": t, "range_error": np.array([0.01, 0.2, 0.01, 0.01, 0.01])}
    assert settling_time(one, 0.05) == pytest.approx(0.7)
    assert np.isnan(settling_time({"t": t, "range_error": np.array([0.0, 0.0, 0.0, 0.0, 0.06])}, 0.05))


def test_compute_uses_a_5_cm_band_by_default():
    """The documented default settling band is 0.05 m: an error of 0.06 m is outside it, 0.04 m inside."""
    c = _cols()
    c["range_error"] = np.array([0.06, 0.04, 0.04, 0.04, 0.04, 0.04])
    assert compute(c, ts=0.1)["settling_time"] == pytest.approx(0.1)


@pytest.mark.parametrize("name, by_hand", [
    ("total_error", 1.79), ("iae", 0.179), ("max_error", 1.0), ("limited_share", 2 / 6),
    # NumPy's linear rule: position 0.95·(6 − 1) = 4.75, three quarters from the 5th to the 6th sorted value
    ("compute_time_p95_s", 5e-3 + 0.75 * (0.2 - 5e-3)),
    ("deadline_misses", 1)])
def test_each_registered_metric_by_hand(name, by_hand):
    assert METRICS[name](_cols(), 0.1, 0.05) == pytest.approx(by_hand)


def test_wheel_speeds_can_be_passed_apart_from_the_columns():
    """compute(…, wheel_speeds_mps=(S_R, S_L)) uses those, not columns of the same name."""
    c = _cols()
    got = compute(c, ts=0.1, wheel_speeds_mps=(np.full(6, 0.5), np.zeros(6)))["control_effort"]
    assert got == pytest.approx(6 * 0.25 * 0.1)


def test_single_precision_columns_are_measured_in_double_precision():
    """float32 columns (a CSV read with a narrow dtype) give the metrics of their float64 values."""
    c64 = {k: (v.astype(float) if v.dtype != bool else v) for k, v in _cols().items()}
    c64["range_error"] = np.linspace(0.01, 1.0, 6) / 3.0
    c32 = {k: (v.astype(np.float32) if v.dtype != bool else v) for k, v in c64.items()}
    exact = compute({k: (v.astype(float) if v.dtype != bool else v) for k, v in c32.items()}, ts=0.1)
    got = compute(c32, ts=0.1)
    for name, value in exact.items():
        assert got[name] == pytest.approx(value, rel=1e-15, abs=0, nan_ok=True), name
