"""Sweep figures drawn from a sweep's ``runs.csv`` only: a metric against a swept value (median
and interquartile band over the samples, one line per group) and metric distributions (box plots).

Each ``plot_*`` function takes an ``ax`` and returns the artists it drew; ``figure_*`` makes a
whole :class:`matplotlib.figure.Figure` (no pyplot, no global state).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes


def group_label(key: Any, group: Sequence[str]) -> str:
    """Legend label of a group key.

    Examples
    --------
    >>> group_label(("fuzzy", "forward"), ["controller", "direction"])
    'fuzzy, forward'
    >>> group_label(("fuzzy", 0.5), ["controller", "scale"])
    'fuzzy, scale=0.5'
    """
    parts = key if isinstance(key, tuple) else (key,)
    named = [str(p) if name in ("controller", "trajectory", "direction") or isinstance(p, str) else f"{name}={p:g}"
             for name, p in zip(group, parts)]
    return ", ".join(named) if group else "all"


def _groups(runs: "pd.DataFrame", group: Sequence[str]) -> list[tuple[Any, "pd.DataFrame"]]:
    if not group:
        return [("all", runs)]
    return [(k, g) for k, g in runs.groupby(list(group), observed=True, sort=True)]


def plot_metric_lines(ax: "Axes", runs: "pd.DataFrame", x: str, metric: str, group: Sequence[str],
                      marks: Mapping[str, float] | None = None, references: Mapping[str, float] | None = None,
                      log_x: bool = False) -> list[Any]:
    """``metric`` against ``x``: median over samples, band between the quartiles, one line per group.

    ``marks`` are labelled vertical lines (e.g. each controller's median compute time [s] on a
    Ts axis); ``references`` labelled horizontal lines (e.g. the paper's values).
    """
    handles: list[Any] = []
    for i, (key, g) in enumerate(_groups(runs, group)):
        g = g.dropna(subset=[x, metric])
        if g.empty:  # e.g. a controller the swept option does not belong to
            continue
        stats = g.groupby(x)[metric].quantile([0.25, 0.5, 0.75]).unstack()
        xs = stats.index.to_numpy(dtype=float)
        line = ax.plot(xs, stats[0.5], marker="os^v"[i % 4], ms=3, lw=1.5, ls=("-", "--")[i % 2],
                       label=group_label(key, group))
        handles += line
        if len(g) > len(stats):
            handles.append(ax.fill_between(xs, stats[0.25], stats[0.75], color=line[0].get_color(), alpha=0.2, lw=0))
    for i, (label, value) in enumerate((marks or {}).items()):
        handles.append(ax.axvline(value, color=f"C{i}", ls=":", lw=1.2, label=label))
    for label, value in (references or {}).items():
        handles.append(ax.axhline(value, color="0.3", ls="--", lw=0.9))
        handles.append(ax.annotate(label, (0.99, value), xycoords=("axes fraction", "data"), fontsize=8,
                                   ha="right", va="bottom", color="0.3"))
    if log_x:
        from matplotlib.ticker import NullFormatter

        ax.set_xscale("log")
        ticks = np.unique(runs[x].dropna().to_numpy(dtype=float))
        low, high = ax.get_xlim()
        if 0 < len(ticks) <= 12 and high / low < 100:  # value ticks only when they cannot crowd
            ax.set_xticks(ticks, [f"{t:g}" for t in ticks], fontsize=8)
            ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(x)
    ax.set_ylabel(metric)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return handles


def plot_metric_boxes(ax: "Axes", runs: "pd.DataFrame", metric: str, group: Sequence[str]) -> dict[str, Any]:
    """Box plot of ``metric`` per group (NaN values, e.g. never settled, left out and counted)."""
    groups = _groups(runs, group)
    data = [g[metric].dropna().to_numpy(dtype=float) for _, g in groups]
    labels = [f"{group_label(k, group)}\n(n={len(d)}{', %d NaN' % (len(g) - len(d)) if len(g) > len(d) else ''})"
              for (k, g), d in zip(groups, data)]
    out = ax.boxplot([d if len(d) else np.array([np.nan]) for d in data], showfliers=True, whis=1.5)
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=8)
    ax.set_ylabel(metric)
    ax.grid(True, axis="y", alpha=0.3)
    return dict(out)


def figure_lines(runs: "pd.DataFrame", x: str, metrics: Sequence[str], group: Sequence[str], title: str,
                 marks: Mapping[str, float] | None = None, references: Mapping[str, float] | None = None,
                 log_x: bool = False) -> Figure:
    """One panel per metric of :func:`plot_metric_lines`."""
    fig = Figure(figsize=(6.4, 3.6 * len(metrics)), layout="constrained")
    axes = fig.subplots(len(metrics), 1, squeeze=False)[:, 0]
    for ax, m in zip(axes, metrics):
        plot_metric_lines(ax, runs, x, m, group, marks, references if m == metrics[0] else None, log_x)
    fig.suptitle(title, fontsize=10)
    return fig


def figure_boxes(runs: "pd.DataFrame", metrics: Sequence[str], group: Sequence[str], title: str) -> Figure:
    """One panel per metric of :func:`plot_metric_boxes`, side by side."""
    fig = Figure(figsize=(4.2 * len(metrics), 4.2), layout="constrained")
    axes = fig.subplots(1, len(metrics), squeeze=False)[0]
    for ax, m in zip(axes, metrics):
        plot_metric_boxes(ax, runs, m, group)
    fig.suptitle(title, fontsize=10)
    return fig
