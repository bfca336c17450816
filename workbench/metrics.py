"""Run metrics: name → function of a run's columns (the ``runs.csv`` columns).

e(k) is the Euclidean position error between robot and reference point at sample k [m]
(= the range error ε_b, Eq. 13). Ts is the sample time [s].

==============================  ==========================================================  ======
name                            definition                                                  unit
==============================  ==========================================================  ======
total_error                     Σ_k e(k): the usual reading of the paper's Table 4            m
                                "error quantity" (the paper does not define it)
iae                             Σ_k |e(k)|·Ts (integral of absolute error)                   m·s
ise                             Σ_k e(k)²·Ts (integral of squared error)                     m²·s
rms_error                       √(mean_k e(k)²)                                              m
max_error                       max_k e(k)                                                   m
settling_time                   first t after which e stays ≤ band to the end (NaN if never) s
mean_error_after_transient      mean of e(k) for t ≥ settling_time (NaN if never settles)    m
control_effort                  Σ_k (S_R(k)² + S_L(k)²)·Ts, applied wheel-centre speeds       m²/s
limited_share                   share of steps where Eq. 9 or Eq. 10 changed the command     1
compute_time_median_s           median controller call time (perf_counter_ns)                s
compute_time_p95_s              95th percentile of the controller call time                  s
compute_time_max_s              largest controller call time                                 s
compute_time_total_s            sum of controller call times over the run                    s
deadline_misses                 number of steps whose controller call took longer than Ts    1
==============================  ==========================================================  ======
"""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

Columns = Mapping[str, np.ndarray]


def _e(c: Columns) -> np.ndarray:
    return np.asarray(c["range_error"], dtype=float)


def settling_time(c: Columns, band: float) -> float:
    """First time after which the position error stays within ``band`` [m] to the end.

    Examples
    --------
    >>> settling_time({"t": np.arange(5.0), "range_error": np.array([1, .5, .01, .2, .01])}, 0.05)
    4.0
    """
    e, t = _e(c), np.asarray(c["t"], dtype=float)
    outside = np.nonzero(e > band)[0]
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return float(t[last + 1]) if last + 1 < len(t) else float("nan")


def _after_transient(c: Columns, ts: float, band: float) -> float:
    ts_ = settling_time(c, band)
    if np.isnan(ts_):
        return float("nan")
    e = _e(c)[np.asarray(c["t"]) >= ts_]
    return float(e.mean())


Metric = Callable[[Columns, float, float], float]

#: Registry: metric name → f(columns, Ts, settling band).
METRICS: dict[str, Metric] = {
    "total_error": lambda c, ts, band: float(_e(c).sum()),
    "iae": lambda c, ts, band: float(np.abs(_e(c)).sum() * ts),
    "ise": lambda c, ts, band: float((_e(c) ** 2).sum() * ts),
    "rms_error": lambda c, ts, band: float(np.sqrt(np.mean(_e(c) ** 2))),
    "max_error": lambda c, ts, band: float(_e(c).max()),
    "settling_time": lambda c, ts, band: settling_time(c, band),
    "mean_error_after_transient": _after_transient,
    "control_effort": lambda c, ts, band: float(np.sum(np.asarray(c["s_right"]) ** 2 + np.asarray(c["s_left"]) ** 2) * ts),
    "limited_share": lambda c, ts, band: float(np.mean(c["limited"])),
    "compute_time_median_s": lambda c, ts, band: float(np.median(c["compute_time_s"])),
    "compute_time_p95_s": lambda c, ts, band: float(np.percentile(c["compute_time_s"], 95)),
    "compute_time_max_s": lambda c, ts, band: float(np.max(c["compute_time_s"])),
    "compute_time_total_s": lambda c, ts, band: float(np.sum(c["compute_time_s"])),
    "deadline_misses": lambda c, ts, band: int(np.sum(np.asarray(c["compute_time_s"]) > ts)),
}

#: Units of each metric, for tables and the column dictionary.
UNITS: dict[str, str] = {
    "total_error": "m", "iae": "m·s", "ise": "m²·s", "rms_error": "m", "max_error": "m",
    "settling_time": "s", "mean_error_after_transient": "m", "control_effort": "m²/s",
    "limited_share": "1", "compute_time_median_s": "s", "compute_time_p95_s": "s",
    "compute_time_max_s": "s", "compute_time_total_s": "s", "deadline_misses": "1",
}


def compute(columns: Columns, ts: float, band: float = 0.05, wheel_speeds_mps: tuple[np.ndarray, np.ndarray] | None = None) -> dict[str, float]:
    """All metrics of one run. ``columns`` must hold ``t, range_error, limited, compute_time_s``
    and the applied wheel-centre speeds ``s_right, s_left`` [m/s] (or pass them in
    ``wheel_speeds_mps``)."""
    cols = dict(columns)
    if wheel_speeds_mps is not None:
        cols["s_right"], cols["s_left"] = wheel_speeds_mps
    return {name: f(cols, ts, band) for name, f in METRICS.items()}
