"""What a rubric can measure on a run: the run metrics of :mod:`workbench.metrics` plus a few
that matter for teaching (mean lag, distance from the reference path, chattering).

Every measure is ``f(columns, ts, band) -> float`` on a run's step columns, optionally cut to
``t >= after`` first (:func:`measure`). Units are in :data:`UNITS`.
"""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from workbench.metrics import METRICS, UNITS as METRIC_UNITS

Columns = Mapping[str, np.ndarray]


def path_distance(x: np.ndarray, y: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Distance [m] of each point (x, y) to the polyline (px, py).

    Examples
    --------
    >>> path_distance(np.array([0.5, 2.0]), np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, 0.0])).tolist()
    [1.0, 1.0]
    """
    ax, ay, bx, by = px[:-1], py[:-1], px[1:], py[1:]
    dx, dy = bx - ax, by - ay
    length2 = np.where(dx * dx + dy * dy > 0, dx * dx + dy * dy, 1.0)
    best = np.full(len(x), np.inf)
    for start in range(0, len(x), 256):  # bounded memory: 256 points × segments at a time
        xs, ys = x[start:start + 256, None], y[start:start + 256, None]
        u = np.clip(((xs - ax) * dx + (ys - ay) * dy) / length2, 0.0, 1.0)
        d = np.hypot(ax + u * dx - xs, ay + u * dy - ys).min(axis=1)
        best[start:start + 256] = d
    return best


def _path_deviation(c: Columns, ts: float, band: float) -> float:
    path = c.get("path_x"), c.get("path_y")
    px = np.asarray(path[0] if path[0] is not None else c["x_ref"], float)
    py = np.asarray(path[1] if path[1] is not None else c["y_ref"], float)
    return float(path_distance(np.asarray(c["x"], float), np.asarray(c["y"], float), px, py).max())


def _chatter(c: Columns, ts: float, band: float) -> float:
    w = np.asarray(c["omega_cmd"], float)
    return float(np.abs(np.diff(w)).mean()) if len(w) > 1 else 0.0


#: name → measure; the run metrics first.
MEASURES: dict[str, Callable[[Columns, float, float], float]] = {
    **METRICS,
    "mean_error": lambda c, ts, band: float(np.mean(np.asarray(c["range_error"], float))),
    "path_deviation": _path_deviation,
    "omega_chatter": _chatter,
}

#: Units of every measure.
UNITS: dict[str, str] = {**METRIC_UNITS, "mean_error": "m", "path_deviation": "m", "omega_chatter": "rad/s"}

#: What each teaching measure means, in words a student reads.
WORDS: dict[str, str] = {
    "total_error": "total position error (sum over samples)", "rms_error": "RMS position error",
    "max_error": "largest position error", "settling_time": "settling time",
    "mean_error_after_transient": "mean position error after settling", "mean_error": "mean position error",
    "path_deviation": "largest distance from the reference path", "omega_chatter": "mean change of ω per step",
"control_effort": "control effort",
    "limited_share": "share of limited steps", "iae": "integral of absolute error", "ise": "integral of squared error",
}


def measure(name: str, columns: Columns, ts: float, band: float, after: float = 0.0) -> float:
    """Measure ``name`` on the steps with ``t >= after`` [s] (NaN if there are none).

    Examples
    --------
    >>> cols = {"t": np.array([0.0, 1.0, 2.0]), "range_error": np.array([1.0, 0.2, 0.4])}
    >>> measure("mean_error", cols, 1.0, 0.05, after=1.0)
    0.30000000000000004
    """
    t = np.asarray(columns["t"], float)
    keep = t >= after - 1e-9
    if not keep.any():
        return float("nan")
    cut = {k: (np.asarray(v)[keep] if not k.startswith("path_") and np.ndim(v) == 1 and len(v) == len(t) else v)
           for k, v in columns.items()}
    return float(MEASURES[name](cut, ts, band))
