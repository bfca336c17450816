"""Run figures drawn from the tidy step table (never from live objects): paths against the
reference (paper Figs. 10–11), per-step processing time (Figs. 12–13), commands against their
limits (Figs. 14–15) and the position error of all controllers on one plot.

Each ``plot_*`` function takes an ``ax`` (or a sequence of them) and returns the artists, as
python-control's plot functions do; ``figure_*`` functions make a whole
:class:`matplotlib.figure.Figure` (no pyplot, no global state).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes


def _controllers(steps: "pd.DataFrame") -> list[str]:
    return list(dict.fromkeys(steps["controller"].astype(str)))


#: Line styles cycled per controller, so series that coincide stay distinguishable.
STYLES = ("-", "--", "-.", ":")


def _name(names: Mapping[str, str] | None, label: str) -> str:
    """The display name of a run label (the label itself when no name is given)."""
    return names.get(label, label) if names else label


def plot_path(ax: "Axes", run: "pd.DataFrame", label: str, arrow_every_s: float = 2.0) -> list[Any]:
    """Robot path against the reference path of one run (x, y in metres).

    The robot path is coloured by time (colour bar in seconds) with arrows in the direction of
    travel every ``arrow_every_s``, so a path that doubles back (Eq. 30's cusps) reads in order;
    the reference is drawn on top, thin and dashed, so it stays visible where the robot is on it.
    Circle: robot start, square: robot end, triangle: reference start."""
    from matplotlib.collections import LineCollection

    timed = "t" in run
    t = run["t"].to_numpy(dtype=float) if timed else np.arange(len(run), dtype=float)
    x, y = run["x"].to_numpy(dtype=float), run["y"].to_numpy(dtype=float)
    pts = np.column_stack((x, y))
    segs = np.stack((pts[:-1], pts[1:]), axis=1)
    lc = LineCollection(list(segs), cmap="viridis", lw=2.4, alpha=0.85, label=f"{label} (colour: t)", zorder=2)
    lc.set_array(0.5 * (t[:-1] + t[1:]))
    ax.add_collection(lc)
    h: list[Any] = [lc]
    h += ax.plot(run["x_ref"], run["y_ref"], color="k", lw=0.9, ls=(0, (4, 3)), label="reference", zorder=4)
    dt = float(t[1] - t[0]) if len(t) > 1 and timed else 0.1
    step = max(1, int(round(arrow_every_s / dt)))
    idx = np.arange(step // 2, len(t) - 1, step)
    dx, dy = x[idx + 1] - x[idx], y[idx + 1] - y[idx]
    norm = np.hypot(dx, dy)
    moving = norm > 1e-9
    idx, dx, dy, norm = idx[moving], dx[moving], dy[moving], norm[moving]
    if idx.size:
        h.append(ax.quiver(x[idx], y[idx], dx / norm, dy / norm, t[idx], cmap="viridis", clim=(t[0], t[-1]),
                           angles="xy", scale_units="inches", scale=5.0, width=0.006, pivot="mid", zorder=3))
    lc.set_clim(t[0], t[-1])
    h += ax.plot(x[:1], y[:1], "o", color="tab:green", mec="k", ms=7, label="robot start", zorder=5)
    h += ax.plot(x[-1:], y[-1:], "s", color="tab:red", mec="k", ms=6, label="robot end", zorder=5)
    h += ax.plot(run["x_ref"].iloc[:1], run["y_ref"].iloc[:1], "^", color="w", mec="k", ms=7, label="reference start", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.figure.colorbar(lc, ax=ax, label="t [s]" if timed else "sample k [-]", fraction=0.05, pad=0.02)
    return h


def new_figure(width: float, height: float, left: float = 0.75, right: float = 0.2, bottom: float = 0.55, top: float = 0.4,
            hspace: float = 0.12) -> Figure:
    """A figure with fixed margins in inches: no layout engine, so saving PNG and SVG lays out
    nothing (tight/constrained layout costs most of a report's drawing time)."""
    fig = Figure(figsize=(width, height))
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height, top=1 - top / height,
                        hspace=hspace * 2)
    return fig


def _log_axis(ax: "Axes") -> None:
    """Log y axis with labelled decades only (minor labels would each be parsed as mathtext)."""
    from matplotlib.ticker import LogLocator, NullFormatter

    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10, numticks=12))
    ax.yaxis.set_minor_formatter(NullFormatter())


def figure_path(run: "pd.DataFrame", label: str, scenario: str) -> Figure:
    """Path followed by one controller against the reference (paper Figs. 10–11)."""
    fig = new_figure(6.8, 5.0, right=0.85)
    ax = fig.subplots()
    plot_path(ax, run, label)
    ax.set_title(f"{label} — {scenario}: path", fontsize=10)
    ax.legend(fontsize=7, loc="best", framealpha=0.9)
    return fig


def plot_compute_time(ax: "Axes", steps: "pd.DataFrame", ts: float | None = None,
                      names: Mapping[str, str] | None = None) -> list[Any]:
    """Per-step controller compute time of every controller [s], log scale, with Ts marked."""
    from workbench.report.labels import seconds

    h = []
    for i, name in enumerate(_controllers(steps)):
        run = steps[steps["controller"].astype(str) == name]
        h += ax.plot(run["t"], run["compute_time_s"], lw=0.9, ls=STYLES[i % len(STYLES)],
                     label=f"{_name(names, name)} (median {seconds(float(run['compute_time_s'].median()))})")
    if ts is not None:
        h.append(ax.axhline(ts, color="k", ls=":", lw=1, label=f"Ts = {ts:g} s"))
    _log_axis(ax)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("compute time per step [s]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper right", ncol=2, framealpha=0.9)
    return h


def figure_compute_time(steps: "pd.DataFrame", scenario: str, ts: float, names: Mapping[str, str] | None = None) -> Figure:
    fig = new_figure(8, 4.2)
    ax = fig.subplots()
    plot_compute_time(ax, steps, ts, names)
    ax.set_title(f"Processing time per step — {scenario}", fontsize=10)
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi * 30)          # headroom above Ts for the legend
    return fig


def plot_commands(axes: Sequence["Axes"], run: "pd.DataFrame", s_max: float, omega_max: float) -> list[Any]:
    """v and ω commanded (thin) and applied after Eqs. 9–10 (thick) against ±S_max and ±Ω_max.

    Steps where Eq. 9 or Eq. 10 changed the command are shaded. The y range shows the applied
    command and at most three times the limit of the commanded one; commanded values beyond it
    are marked at the edge (triangles) and the legend states their true extreme."""
    h: list[Any] = []
    t = run["t"].to_numpy(dtype=float)
    limited = run["limited"].astype(bool).to_numpy() if "limited" in run else np.zeros(len(t), bool)
    for ax, cmd, app, lim, sym, unit in ((axes[0], "v_cmd", "v", s_max, "v", "m/s"),
                                         (axes[1], "omega_cmd", "omega", omega_max, "ω", "rad/s")):
        c, a = run[cmd].to_numpy(dtype=float), run[app].to_numpy(dtype=float)
        if limited.any():
            h.append(ax.fill_between(t, 0, 1, where=limited, transform=ax.get_xaxis_transform(), color="0.88",
                                     step="mid", label="limited by Eq. 9 or 10", zorder=0))
        h += ax.plot(t, c, lw=0.9, color="C0", label="commanded", zorder=2)
        h += ax.plot(t, a, lw=1.8, color="C1", alpha=0.85, label="applied (after Eqs. 9–10)", zorder=3)
        h.append(ax.axhline(lim, color="r", ls="--", lw=0.9, label=f"±{'S' if sym == 'v' else 'Ω'}_max"))
        h.append(ax.axhline(-lim, color="r", ls="--", lw=0.9))
        span = max(float(np.nanmax(np.abs(a))), lim) * 1.15
        cmax = float(np.nanmax(np.abs(c)))
        top = max(span, min(cmax * 1.05, 3 * lim))
        ax.set_ylim(-top, top)
        off = np.abs(c) > top
        if off.any():
            k = int(np.nanargmax(np.abs(c)))
            edge = np.sign(c[off]) * top * 0.97
            h.append(ax.scatter(t[off], edge, marker="^", s=18, color="C0", zorder=4, clip_on=False,
                                label=f"commanded off scale: extreme {c[k]:.3g} {unit} at t = {t[k]:g} s"))
            ax.scatter(t[off & (c < 0)], -np.full(int((off & (c < 0)).sum()), top * 0.97), marker="v", s=18,
                       color="C0", zorder=4)
        ax.set_ylabel(f"{sym} [{unit}]")
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper right", ncol=2, framealpha=0.9)
    axes[1].set_xlabel("t [s]")
    return h


def figure_commands(run: "pd.DataFrame", label: str, scenario: str, s_max: float, omega_max: float) -> Figure:
    """v and ω of one controller against their limits (paper Figs. 14–15)."""
    fig = new_figure(7.2, 5.6, left=0.8, hspace=0.22)
    axes = fig.subplots(2, 1, sharex=True)
    plot_commands(axes, run, s_max, omega_max)
    axes[0].set_title(f"{label} — {scenario}: commands", fontsize=10)
    return fig


def overlapping_series(steps: "pd.DataFrame", column: str, rel: float = 1e-3) -> dict[str, tuple[str, float]]:
    """Label → (earlier label, max |difference|) for each run whose ``column`` stays within
    ``rel`` × the larger series' peak of an earlier run's at every step: on a plot the two
    lines lie on top of each other. A difference of 0.0 means identical."""
    runs = {name: steps[steps["controller"].astype(str) == name][column].to_numpy(dtype=float) for name in _controllers(steps)}
    close: dict[str, tuple[str, float]] = {}
    names = list(runs)
    for i, b in enumerate(names):
        for a in names[:i]:
            if a in close or runs[a].shape != runs[b].shape:
                continue
            diff = float(np.max(np.abs(runs[a] - runs[b]))) if runs[a].size else 0.0
            if diff <= rel * max(float(np.max(np.abs(runs[a]))), float(np.max(np.abs(runs[b]))), 1e-300):
                close[b] = (a, diff)
                break
    return close


def plot_errors(ax: "Axes", steps: "pd.DataFrame", names: Mapping[str, str] | None = None) -> list[Any]:
    """Position error (range error ε_b) over time, one line per controller. Each controller has
    its own line style; a run whose error lies on an earlier one's says so in the legend
    ("identical to", or "within Δ of") and is drawn with markers, so neither line hides the other."""
    h = []
    close = overlapping_series(steps, "range_error")
    for i, name in enumerate(_controllers(steps)):
        run = steps[steps["controller"].astype(str) == name]
        label = _name(names, name)
        extra: dict[str, Any] = {}
        if name in close:
            other, diff = close[name]
            label += f": identical to {_name(names, other)}" if diff == 0.0 else \
                f": within {diff:.2g} m of {_name(names, other)} at every step"
            extra = {"marker": "o", "ms": 3.5, "markevery": 10, "mfc": "none"}
        h += ax.plot(run["t"], run["range_error"], lw=1.3, ls=STYLES[i % len(STYLES)], label=label, **extra)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position error ε_b [m]")
    _log_axis(ax)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    return h


def figure_errors(steps: "pd.DataFrame", scenario: str, names: Mapping[str, str] | None = None) -> Figure:
    fig = new_figure(8, 4.2)
    ax = fig.subplots()
    plot_errors(ax, steps, names)
    ax.set_title(f"Position error, all controllers — {scenario}", fontsize=10)
    return fig


def saved(name: str, svg: bool = True) -> list[str]:
    """The files :func:`save` writes for ``name``, relative to the report.

    Examples
    --------
    >>> saved("errors_paper")
    ['figures/errors_paper.png', 'figures/errors_paper.svg']
    """
    return [f"figures/{name}.png"] + ([f"figures/{name}.svg"] if svg else [])


def save(fig: Figure, report: Any, name: str, svg: bool = True) -> list[str]:
    """Save ``fig`` as ``figures/name.png`` (and ``.svg``) under the report folder ``report``
    through :func:`workbench.report.audit.save_figure`; returns the paths relative to it."""
    from pathlib import Path

    from workbench.report.audit import save_figure

    save_figure(fig, Path(report) / "figures" / f"{name}.png", svg=svg)
    return saved(name, svg)
