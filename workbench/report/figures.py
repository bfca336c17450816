"""Run figures drawn from the tidy step table (never from live objects): paths against the
reference (paper Figs. 10–11), per-step processing time (Figs. 12–13), commands against their
limits (Figs. 14–15) and the position error of all controllers on one plot.

Each ``plot_*`` function takes an ``ax`` (or a sequence of them) and returns the artists, as
python-control's plot functions do; ``figure_*`` functions make a whole
:class:`matplotlib.figure.Figure` (no pyplot, no global state).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes


def _controllers(steps: "pd.DataFrame") -> list[str]:
    return list(dict.fromkeys(steps["controller"].astype(str)))


def plot_path(ax: "Axes", run: "pd.DataFrame", label: str) -> list[Any]:
    """Robot path against the reference path of one run (x, y in metres)."""
    h = ax.plot(run["x_ref"], run["y_ref"], color="0.55", lw=1.2, ls="--", label="reference")
    h += ax.plot(run["x"], run["y"], lw=1.6, label=label)
    h += ax.plot(run["x"].iloc[:1], run["y"].iloc[:1], "o", color=h[-1].get_color(), ms=5, label="start")
    h += ax.plot(run["x_ref"].iloc[:1], run["y_ref"].iloc[:1], "s", color="0.4", ms=4, label="reference start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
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
    fig = new_figure(5.2, 4.4)
    ax = fig.subplots()
    plot_path(ax, run, label)
    ax.set_title(f"{label} — {scenario}")
    ax.legend(fontsize=7, loc="best")
    return fig


def plot_compute_time(ax: "Axes", steps: "pd.DataFrame", ts: float | None = None) -> list[Any]:
    """Per-step controller compute time of every controller [s], log scale, with Ts marked."""
    h = []
    for name in _controllers(steps):
        run = steps[steps["controller"].astype(str) == name]
        h += ax.plot(run["t"], run["compute_time_s"], lw=0.9, label=f"{name} (median {run['compute_time_s'].median() * 1e6:.3g} µs)")
    if ts is not None:
        h.append(ax.axhline(ts, color="k", ls=":", lw=1, label=f"Ts = {ts:g} s"))
    _log_axis(ax)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("compute time per step [s]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return h


def figure_compute_time(steps: "pd.DataFrame", scenario: str, ts: float) -> Figure:
    fig = new_figure(8, 3.8)
    ax = fig.subplots()
    plot_compute_time(ax, steps, ts)
    ax.set_title(f"Processing time per step — {scenario}")
    return fig


def plot_commands(axes: Sequence["Axes"], run: "pd.DataFrame", s_max: float, omega_max: float) -> list[Any]:
    """v and ω commanded (thin) and applied (thick) against ±S_max and ±Ω_max."""
    h = []
    for ax, cmd, app, lim, unit in ((axes[0], "v_cmd", "v", s_max, "v [m/s]"), (axes[1], "omega_cmd", "omega", omega_max, "ω [rad/s]")):
        h += ax.plot(run["t"], run[cmd], lw=0.8, alpha=0.7, label="commanded")
        h += ax.plot(run["t"], run[app], lw=1.5, label="applied (Eqs. 9–10)")
        for sign in (1, -1):
            h.append(ax.axhline(sign * lim, color="r", ls="--", lw=0.9))
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
        span = max(float(np.nanmax(np.abs(run[app]))), lim) * 1.15
        cmax = float(np.nanmax(np.abs(run[cmd])))
        ax.set_ylim(-max(span, min(cmax * 1.05, 3 * lim)), max(span, min(cmax * 1.05, 3 * lim)))
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7, loc="upper right")
    return h


def figure_commands(run: "pd.DataFrame", label: str, scenario: str, s_max: float, omega_max: float) -> Figure:
    """v and ω of one controller against their limits (paper Figs. 14–15)."""
    fig = new_figure(6.4, 4.6, left=0.8)
    axes = fig.subplots(2, 1, sharex=True)
    plot_commands(axes, run, s_max, omega_max)
    axes[0].set_title(f"{label} — {scenario}")
    return fig


def plot_errors(ax: "Axes", steps: "pd.DataFrame") -> list[Any]:
    """Position error (range error ε_b) over time, one line per controller."""
    h = []
    for name in _controllers(steps):
        run = steps[steps["controller"].astype(str) == name]
        h += ax.plot(run["t"], run["range_error"], lw=1.3, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position error [m]")
    _log_axis(ax)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return h


def figure_errors(steps: "pd.DataFrame", scenario: str) -> Figure:
    fig = new_figure(8, 3.8)
    ax = fig.subplots()
    plot_errors(ax, steps)
    ax.set_title(f"Position error, all controllers — {scenario}")
    return fig


def save(fig: Figure, report: Any, name: str, svg: bool = True) -> list[str]:
    """Save ``fig`` as ``figures/name.png`` (and ``.svg``) under the report folder ``report``;
    returns the paths relative to it."""
    from pathlib import Path

    folder = Path(report) / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    fig.savefig(folder / f"{name}.png", dpi=110)
    names = [f"figures/{name}.png"]
    if svg:
        fig.savefig(folder / f"{name}.svg")
        names.append(f"figures/{name}.svg")
    return names
