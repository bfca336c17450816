"""Benchmark: user inputs that used to run away, measured against the reference they replace.

- CSV trajectory smoothing: :func:`workbench.smoothing.smoothing_spline` against
  :func:`scipy.interpolate.make_smoothing_spline` (GCV, the reference) on the same noisy
  circle, as a speed ratio and as the largest difference of the fitted curves in units of the
  noise σ (the two choose λ by the same criterion; ours on a grid refined by a parabola);
- loading a whole scenario with a 100 000-row CSV (a 1 000 000-row one unless quick), imports
  excluded: the scenario is read, validated, the CSV parsed and fitted, the reference sampled.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from workbench.bench import Figure, median_time

NOISE = 1e-3   # σ of the position noise of the benchmark CSV [m]


def _circle(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 60.0, n)
    rng = np.random.default_rng(seed)
    xy = np.c_[1.0 + np.cos(0.2 * t), np.sin(0.2 * t)] + NOISE * rng.standard_normal((n, 2))
    return t, xy


def _scenario(folder: Path, n: int) -> Path:
    t, xy = _circle(n)
    with open(folder / f"c{n}.csv", "w", encoding="utf-8") as fh:
        fh.write("t,x,y\n")
        np.savetxt(fh, np.c_[t, xy], delimiter=",", fmt="%.10g")
    path = folder / f"s{n}.toml"
    path.write_text(f'[trajectory]\nname = "csv"\npath = "c{n}.csv"\n[simulation]\nts = 0.1\nduration = 59.0\n'
                    '[initial]\npose = [2.0, 0.0, 1.5708]\n', encoding="utf-8")
    return path


def suite(quick: bool) -> list[Figure]:
    from scipy.interpolate import make_smoothing_spline

    from workbench.scenario import load_scenario
    from workbench.smoothing import smoothing_spline

    n = 1000 if quick else 2000
    t, xy = _circle(n)
    ref = median_time(lambda: [make_smoothing_spline(t, xy[:, i]) for i in range(2)], repeats=1 if quick else 3, warmup=0)
    ours = median_time(lambda: smoothing_spline(t, xy), repeats=3 if quick else 7)
    fit_ref = np.c_[[make_smoothing_spline(t, xy[:, i])(t) for i in range(2)]].T
    fit_ours = smoothing_spline(t, xy)[0](t)
    gap = float(np.max(np.abs(fit_ref - fit_ours))) / NOISE
    figures = [
        Figure(f"csv_spline_{n}_points_speedup", ref / ours, "x scipy", ">= 5x", ref / ours >= 5,
               f"scipy make_smoothing_spline (GCV) {ref:.3g} s vs ours {ours:.3g} s, x and y of {n} points"),
        Figure(f"csv_spline_{n}_points_difference", gap, "noise sigma", "<= 0.5", gap <= 0.5,
               "largest |ours - scipy| of the fitted positions, in units of the noise sigma"),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for rows in (100_000,) if quick else (100_000, 1_000_000):
            path = _scenario(Path(tmp), rows)
            seconds = median_time(lambda: load_scenario(path).reference(), repeats=3 if quick else 5)
            limit = 1.0 if rows <= 100_000 else 5.0
            figures.append(Figure(f"csv_load_{rows}_rows", seconds, "s", f"< {limit:g} s", seconds < limit,
                                  "load_scenario: read, validate, parse, fit, sample the reference (imports excluded)"))
    return figures
