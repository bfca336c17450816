"""Figures of ``workbench tune``: the convergence of a study (every trial's objective and the best
so far against the trial number, the untuned objective as a line). Figures are
:class:`matplotlib.figure.Figure` objects (no pyplot); the caller writes their PNG bytes."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure


def plot_convergence(ax: Any, numbers: Sequence[int], values: Sequence[float], baseline: float,
                     label: str = "objective") -> list[Any]:
    """Trial objectives (dots; failed trials are not drawn), the best so far (step line) and the
    untuned controller's objective (dashed) on ``ax``; returns the artists."""
    n = np.asarray(numbers, dtype=float)
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    best = np.fmin.accumulate(np.where(ok, v, np.inf)) if len(v) else v
    artists = list(ax.plot(n[ok], v[ok], ".", color="0.55", ms=4, label="trial"))
    shown = np.isfinite(best)
    artists += ax.step(n[shown], best[shown], where="post", color="C0", lw=1.8, label="best so far")
    if np.isfinite(baseline):
        artists.append(ax.axhline(baseline, color="C3", ls="--", lw=1.2, label=f"untuned {baseline:.4g}"))
    ax.set_xlabel("trial")
    ax.set_ylabel(label)
    if ok.any():   # trials far worse than the untuned controller would flatten the curve: cut, and say so
        low = float(np.nanmin(v[ok]))
        ref = baseline if np.isfinite(baseline) else float(np.nanmedian(v[ok]))
        top = max(ref, low) + max(1.5 * (max(ref, low) - low), 0.5 * abs(max(ref, low)))
        above = int(np.sum(v[ok] > top))
        if above:
            ax.set_ylim(low - 0.05 * (top - low), top)
            ax.text(0.01, 0.98, f"{above} trial(s) above the axis", transform=ax.transAxes, va="top", fontsize=8,
                    color="0.4")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    return artists


def figure_convergence(numbers: Sequence[int], values: Sequence[float], baseline: float, title: str,
                       label: str = "objective") -> Figure:
    """The convergence figure of one study."""
    fig = Figure(figsize=(6.4, 3.6), layout="constrained")
    ax = fig.add_subplot()
    plot_convergence(ax, numbers, values, baseline, label)
    ax.set_title(title, fontsize=10)
    return fig
