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


def mean_error_after_transient(c: Columns, ts: float, band: float) -> float:
    """Mean position error [m] from the settling time on (NaN if the run never settles).

    Examples
    --------
    >>> mean_error_after_transient({"t": np.arange(4.0), "range_error": np.array([1, .5, .01, .03])}, 1.0, 0.05)
    0.02
    """
    settled = settling_time(c, band)
    if np.isnan(settled):
        return float("nan")
    return float(_e(c)[np.asarray(c["t"], dtype=float) >= settled].mean())


# Each metric is f(columns, Ts [s], settling band [m]); the examples are hand calculations on
# e = (0.3, 0.4) m at Ts = 0.1 s.

def total_error(c: Columns, ts: float, band: float) -> float:
    """Σ_k e(k) [m].

    >>> total_error({"range_error": np.array([0.3, 0.4])}, 0.1, 0.05)
    0.7
    """
    return float(_e(c).sum())


def iae(c: Columns, ts: float, band: float) -> float:
    """Σ_k |e(k)|·Ts [m·s].

    >>> round(iae({"range_error": np.array([0.3, -0.4])}, 0.1, 0.05), 12)
    0.07
    """
    return float(np.abs(_e(c)).sum() * ts)


def ise(c: Columns, ts: float, band: float) -> float:
    """Σ_k e(k)²·Ts [m²·s].

    >>> round(ise({"range_error": np.array([0.3, 0.4])}, 0.1, 0.05), 12)
    0.025
    """
    return float((_e(c) ** 2).sum() * ts)


def rms_error(c: Columns, ts: float, band: float) -> float:
    """√(mean_k e(k)²) [m].

    >>> round(rms_error({"range_error": np.array([0.3, 0.4])}, 0.1, 0.05), 12)   # √(0.25/2)
    0.353553390593
    """
    return float(np.sqrt(np.mean(_e(c) ** 2)))


def max_error(c: Columns, ts: float, band: float) -> float:
    """max_k e(k) [m].

    >>> max_error({"range_error": np.array([0.3, 0.4, 0.1])}, 0.1, 0.05)
    0.4
    """
    return float(_e(c).max())


def control_effort(c: Columns, ts: float, band: float) -> float:
    """Σ_k (S_R(k)² + S_L(k)²)·Ts of the applied wheel-centre speeds [m²/s].

    >>> round(control_effort({"s_right": np.array([0.3, 0.4]), "s_left": np.array([0.1, 0.0])}, 0.1, 0.05), 12)
    0.026
    """
    return float(np.sum(np.asarray(c["s_right"], dtype=float) ** 2 + np.asarray(c["s_left"], dtype=float) ** 2) * ts)


def limited_share(c: Columns, ts: float, band: float) -> float:
    """Share of steps where Eq. 9 or Eq. 10 changed the command [1].

    >>> limited_share({"limited": np.array([True, False, False, True])}, 0.1, 0.05)
    0.5
    """
    return float(np.mean(np.asarray(c["limited"], dtype=bool)))


def _times(c: Columns) -> np.ndarray:
    return np.asarray(c["compute_time_s"], dtype=float)


def compute_time_median_s(c: Columns, ts: float, band: float) -> float:
    """Median controller call time [s]."""
    return float(np.median(_times(c)))


def compute_time_p95_s(c: Columns, ts: float, band: float) -> float:
    """95th percentile of the controller call time [s] (linear interpolation, NumPy's default)."""
    return float(np.percentile(_times(c), 95))


def compute_time_max_s(c: Columns, ts: float, band: float) -> float:
    """Largest controller call time [s]."""
    return float(np.max(_times(c)))


def compute_time_total_s(c: Columns, ts: float, band: float) -> float:
    """Sum of the controller call times over the run [s]."""
    return float(np.sum(_times(c)))


def deadline_misses(c: Columns, ts: float, band: float) -> int:
    """Number of steps whose controller call took longer than Ts [1].

    >>> deadline_misses({"compute_time_s": np.array([0.05, 0.1, 0.2])}, 0.1, 0.05)
    1
    """
    return int(np.sum(_times(c) > ts))


Metric = Callable[[Columns, float, float], float]

#: Registry: metric name → f(columns, Ts, settling band).
METRICS: dict[str, Metric] = {
    "total_error": total_error,
    "iae": iae,
    "ise": ise,
    "rms_error": rms_error,
    "max_error": max_error,
    "settling_time": lambda c, ts, band: settling_time(c, band),
    "mean_error_after_transient": mean_error_after_transient,
    "control_effort": control_effort,
    "limited_share": limited_share,
    "compute_time_median_s": compute_time_median_s,
    "compute_time_p95_s": compute_time_p95_s,
    "compute_time_max_s": compute_time_max_s,
    "compute_time_total_s": compute_time_total_s,
    "deadline_misses": deadline_misses,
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
