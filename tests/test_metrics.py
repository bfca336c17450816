"""Metrics against hand calculations on a made-up error signal."""

import numpy as np
import pytest

from workbench.metrics import METRICS, UNITS, compute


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
