"""What decides a report's verdict: the approach / tracking split of every total, and the
comparison repeated over a spread of start poses.

**Split.** Every total error Σ_k e(k) is split at one time T_a per report
(``[verdict] approach_s``): the *approach* part sums the samples with t < T_a, the *tracking*
part those with t ≥ T_a, so the two always add up to the total. T_a is the same for every
controller and scenario, so the tracking parts compare the same window; the table states each
run's settling time beside it, so a run still approaching at T_a is visible.

**Start poses.** The same controllers are simulated from every start pose of a grid about the
reference start point (x_r(0), y_r(0)): distance d [m] and bearing β [deg] place the robot at
(x_r(0) + d cos β, y_r(0) + d sin β), heading θ_r(0) + h [deg], at rest — the polar placement
of the sweeps' ``start.*`` axes (:func:`workbench.sweep.locations.place_start`). The study is
keyed by the run keys behind it and the grid, so a rerun that changed neither copies it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Callable, Mapping

import numpy as np
from pydantic import Field, model_validator

from workbench.files import Definition

if TYPE_CHECKING:
    import pandas as pd


#: Largest start-pose grid a spec may ask for (poses; each costs one run per compared controller).
MAX_POSES = 400

Finite = Annotated[float, Field(allow_inf_nan=False)]


class VerdictSpec(Definition):
    """The ``[verdict]`` table of a report spec."""

    approach_s: float = Field(5.0, gt=0, allow_inf_nan=False,
                              description="split time T_a [s]: approach t < T_a, tracking t ≥ T_a")
    controllers: list[str] = Field(default_factory=list, max_length=2, description="two labels compared over start "
                                   "poses (default: the first two of paper.table4)")
    scenarios: list[str] = Field(default_factory=list, description="scenario names of the start-pose study (default: all)")
    distances: list[Annotated[Finite, Field(ge=0, le=100)]] = Field(
        default_factory=lambda: [0.0, 0.25, 0.5, 1.0, 1.5, 2.0], min_length=1,
        description="start distances from the reference start [m]")
    bearings_deg: list[Finite] = Field(default_factory=lambda: [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0],
                                       min_length=1, description="directions of the start from the reference start [deg]")
    headings_deg: list[Finite] = Field(default_factory=lambda: [0.0], min_length=1,
                                       description="start heading relative to the reference heading at t = 0 [deg]")
    tuning: dict[str, str] = Field(default_factory=dict, description="label → how that controller was tuned "
                                   "(stated in every verdict sentence)")

    @model_validator(mode="after")
    def _sizes(self) -> "VerdictSpec":
        if len(self.controllers) == 1:
            raise ValueError("controllers: name two labels to compare, or none for the first two of paper.table4")
        if len(set(self.controllers)) < len(self.controllers):
            raise ValueError("controllers: the two labels must differ")
        n = len(poses(self))
        if n > MAX_POSES:
            raise ValueError(f"the start-pose grid has {n} poses, more than {MAX_POSES} (each is one run per controller)")
        return self


def poses(v: VerdictSpec) -> list[tuple[float, float, float]]:
    """(distance [m], bearing [deg], heading [deg]) of the grid; distance 0 once per heading."""
    out = []
    for h in v.headings_deg:
        for d in v.distances:
            for b in ([0.0] if d == 0 else v.bearings_deg):
                out.append((float(d), float(b), float(h)))
    return list(dict.fromkeys(out))


def split(steps: "pd.DataFrame", runs: "pd.DataFrame", approach_s: float, names: Mapping[str, str]) -> "pd.DataFrame":
    """The approach / tracking split of every run's total error (see the module docstring)."""
    import pandas as pd

    rows = []
    totals = runs.assign(scenario=runs["scenario"].astype(str), controller=runs["controller"].astype(str))
    totals = totals.set_index(["scenario", "controller"])
    for (scenario, label), run in steps.groupby([steps["scenario"].astype(str), steps["controller"].astype(str)],
                                                sort=False, observed=True):
        t = run["t"].to_numpy(dtype=float)
        e = run["range_error"].to_numpy(dtype=float)
        early = t < approach_s - 1e-9
        approach, tracking = float(e[early].sum()), float(e[~early].sum())
        row = totals.loc[(scenario, label)]
        settle = float(row["settling_time"])
        rows.append({"scenario": scenario, "controller": names.get(label, label),
                     "total_error [m]": float(row["total_error"]),
                     f"approach t < {approach_s:g} s [m]": approach,
                     f"tracking t ≥ {approach_s:g} s [m]": tracking,
                     "approach share [%]": 100.0 * approach / (approach + tracking) if approach + tracking else float("nan"),
                     f"mean error t ≥ {approach_s:g} s [m]": float(e[~early].mean()) if (~early).any() else float("nan"),
                     "settling_time [s]": settle,
                     f"settled by {approach_s:g} s": "yes" if settle == settle and settle <= approach_s else "no"})
    return pd.DataFrame(rows)


def study(planned: list[Any], scenario: str, labels: list[str], v: VerdictSpec,
          build: Callable[[Any], Any], progress: Callable[[str], None] | None = None,
          batch: bool = True) -> "pd.DataFrame":
    """Simulate the ``labels`` runs of ``scenario`` from every start pose of ``v``; one row per
    (pose, controller): distance, bearing, heading, x0, y0, theta0, total, approach and tracking [m].

    The poses of one controller are simulated together by the lockstep batch
    (:func:`workbench.batch.simulate_many`, equal to the one-run loop to 1e-12 per step; laws
    without a batched kernel, and ``batch=False``, take the loop). A run that fails raises its
    error, as the loop does."""
    import pandas as pd

    from workbench.batch import simulate_many

    rows = []
    mine = [r for r in planned if r.scenario.name == scenario and r.label in labels]
    grid = poses(v)
    for r in mine:
        loaded = r.scenario
        ref = loaded.reference()
        ctl = build(r)
        if progress:
            progress(f"start poses: {r.label} on {scenario} from {len(grid)} starts")
        starts = [moved_start(loaded, ref, d, b, h) for d, b, h in grid]
        for (d, b, h), (moved, pose), (res, _) in zip(grid, starts, simulate_many([(m, ctl, ref) for m, _ in starts], batch)):
            if isinstance(res, Exception):
                raise res
            t, e = res.columns["t"], res.columns["range_error"]
            early = t < v.approach_s - 1e-9
            rows.append({"scenario": scenario, "controller": r.label, "distance_m": d, "bearing_deg": b, "heading_deg": h,
                         "x0": pose[0], "y0": pose[1], "theta0": pose[2], "total_error": float(np.sum(e)),
                         "approach_error": float(np.sum(e[early])), "tracking_error": float(np.sum(e[~early]))})
    return pd.DataFrame(rows)


def moved_start(loaded: Any, ref: Any, d: float, b: float, h: float) -> tuple[Any, list[float]]:
    """The scenario ``loaded`` started at distance ``d`` [m], bearing ``b`` [deg] and heading ``h``
    [deg] about its reference start (see the module docstring), and that pose."""
    from workbench.scenario import LoadedScenario
    from workbench.sweep.locations import place_start

    sc = loaded.scenario
    pose = place_start(list(sc.initial.pose), (ref.x[0], ref.y[0], ref.theta[0]), d, math.radians(b), math.radians(h))
    moved = LoadedScenario(sc.model_copy(update={"initial": sc.initial.model_copy(update={"pose": pose})}),
                           loaded.path, loaded.sha256)
    return moved, pose


def own_start(loaded: Any) -> tuple[float, float]:
    """(distance [m], bearing [deg]) of a scenario's own start pose about its reference start."""
    ref = loaded.reference()
    x, y = loaded.scenario.initial.pose[0], loaded.scenario.initial.pose[1]
    return math.hypot(x - ref.x[0], y - ref.y[0]), math.degrees(math.atan2(y - ref.y[0], x - ref.x[0])) % 360.0


def figure(table: "pd.DataFrame", names: Mapping[str, str], scenario: str, approach_s: float,
           paper: Mapping[str, float], own: tuple[float, float]) -> Any:
    """Total and tracking error against the start distance: per controller the median over the
    bearings (line) and their range (band); the paper's Table 4 values as dotted lines; the
    scenario's own start marked."""
    from workbench.report.figures import STYLES, new_figure

    fig = new_figure(10, 4.4, top=0.5, bottom=0.6)
    axes = fig.subplots(1, 2, gridspec_kw={"wspace": 0.28})
    for i, (label, g) in enumerate(table.groupby("controller", sort=False)):
        colour = f"C{i}"
        for ax, col in zip(axes, ("total_error", "tracking_error")):
            stats = g.groupby("distance_m")[col].agg(["median", "min", "max"]).reset_index()
            ax.fill_between(stats["distance_m"], stats["min"], stats["max"], color=colour, alpha=0.18, lw=0)
            ax.plot(stats["distance_m"], stats["median"], color=colour, ls=STYLES[i % len(STYLES)], marker="o", ms=3,
                    label=f"{names.get(label, label)}: median, band = range over bearings")
        if label in paper and paper[label] == paper[label]:
            axes[0].axhline(paper[label], color=colour, ls=":", lw=1.2, label=f"paper Table 4 for it: {paper[label]:g} m")
    for ax in axes:
        ax.axvline(own[0], color="0.3", lw=0.8, ls="--", label=f"scenario's own start ({own[0]:.2g} m, {own[1]:.0f}°)")
        ax.set_xlabel("start distance from the reference start [m]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("total_error Σ e(k) [m]")
    axes[1].set_ylabel(f"tracking part, t ≥ {approach_s:g} s [m]")
    axes[0].set_title("whole run", fontsize=9)
    axes[1].set_title(f"tracking part only (t ≥ {approach_s:g} s)", fontsize=9)
    axes[0].legend(fontsize=6.5, loc="upper left", framealpha=0.9)
    axes[1].set_yscale("log")
    fig.suptitle(f"Verdict over start poses — {scenario}", fontsize=10)
    return fig


def wins(table: "pd.DataFrame", a: str, b: str, column: str) -> "pd.DataFrame":
    """Per start pose, ``column`` of ``a`` and ``b`` and whether ``a`` is lower."""
    import pandas as pd

    keys = ["distance_m", "bearing_deg", "heading_deg"]
    rows = {k: table[(table["controller"] == label).to_numpy()] for k, label in (("a", a), ("b", b))}
    poses_a, poses_b = (rows[k][keys].to_numpy() for k in ("a", "b"))
    if poses_a.shape == poses_b.shape and (poses_a == poses_b).all():   # the same poses in the same order (a study)
        out = pd.DataFrame({**{k: poses_a[:, i] for i, k in enumerate(keys)}, "a": rows["a"][column].to_numpy(),
                            "b": rows["b"][column].to_numpy()}).dropna().reset_index(drop=True)
    else:
        side = {k: rows[k].set_index(keys)[column] for k in ("a", "b")}
        out = pd.DataFrame(side).dropna().reset_index()     # a cheap pivot: pandas' pivot_table costs ~0.1 s a call
    out["a_lower"] = out["a"] < out["b"]
    return out


def by_distance(w: "pd.DataFrame") -> str:
    """'0/1 at 0 m, 3/8 at 0.25 m, …': how many poses ``a`` is lower at, per distance."""
    parts = []
    for d, g in w.groupby("distance_m"):
        parts.append(f"{int(g['a_lower'].sum())}/{len(g)} at {d:g} m")
    return ", ".join(parts)


def write(folder: Path, name: str, table: "pd.DataFrame") -> str:
    """Write the study's table as ``tables/<name>.csv``; returns the relative path."""
    from workbench.results import write_csv

    rel = f"tables/{name}.csv"
    write_csv(table, folder / rel)
    return rel
