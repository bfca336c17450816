"""Figures of grading and of ``workbench diff``: a submission's path (PNG bytes, written atomically
by the caller), membership functions of two rule bases overlaid, and two control curves or
surfaces with their difference. Plot functions take an ``ax`` and return their artists; figures
are :class:`matplotlib.figure.Figure` objects (no pyplot, no global state)."""

from __future__ import annotations

import io
from typing import Any, Mapping

import numpy as np
from matplotlib.figure import Figure


def png_bytes(fig: Figure, dpi: int = 100) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def path_png(columns: Mapping[str, Any], label: str, scenario: str) -> bytes:
    """The path of one run against the reference (as :func:`workbench.report.figures.figure_path`), PNG bytes."""
    import pandas as pd

    from workbench.report.figures import figure_path

    run = pd.DataFrame({k: np.asarray(columns[k]) for k in ("t", "x", "y", "x_ref", "y_ref") if k in columns})
    return png_bytes(figure_path(run, label, scenario))


def plot_overlay(ax: Any, x_a: np.ndarray, terms_a: Mapping[str, np.ndarray], x_b: np.ndarray,
                 terms_b: Mapping[str, np.ndarray], changed: set[str], labels: tuple[str, str]) -> list[Any]:
    """Terms of A dashed and of B solid; changed, added or removed terms in colour, the rest grey."""
    artists: list[Any] = []
    names = list(dict.fromkeys([*terms_a, *terms_b]))
    for k, name in enumerate(names):
        colour = f"C{k % 10}" if name in changed else "0.6"
        if name in terms_a:
            artists += ax.plot(x_a, terms_a[name], ls="--", lw=1.1, color=colour,
                               label=f"{name} ({labels[0]})" if name in changed else None)
        if name in terms_b:
            artists += ax.plot(x_b, terms_b[name], ls="-", lw=1.6, color=colour,
                               label=f"{name} ({labels[1]})" if name in changed else None)
    ax.set_ylim(-0.02, 1.1)
    ax.set_ylabel("membership")
    ax.grid(alpha=0.3)
    if changed:
        ax.legend(fontsize=7, ncol=2)
    return artists


def figure_overlay(variable: str, unit: str, x_a: np.ndarray, terms_a: Mapping[str, np.ndarray], x_b: np.ndarray,
                   terms_b: Mapping[str, np.ndarray], changed: set[str], labels: tuple[str, str]) -> Figure:
    """Membership functions of ``variable`` in A (dashed) and B (solid)."""
    fig = Figure(figsize=(7, 3.2))
    ax = fig.subplots()
    plot_overlay(ax, x_a, terms_a, x_b, terms_b, changed, labels)
    ax.set_xlabel(f"{variable} [{unit}]" if unit else variable)
    ax.set_title(f"{variable}: {labels[0]} dashed, {labels[1]} solid" + ("" if changed else " (unchanged)"))
    fig.tight_layout()
    return fig


def figure_curve_difference(output: str, inputs: tuple[str, ...], axes: list[np.ndarray], a: np.ndarray, b: np.ndarray,
                            labels: tuple[str, str], unit: str = "") -> Figure:
    """One input: both curves and B − A below. Two inputs: A, B and B − A as filled contours."""
    if len(inputs) == 1:
        fig = Figure(figsize=(7, 4.6))
        top, bottom = fig.subplots(2, 1, sharex=True)
        top.plot(axes[0], a, ls="--", label=labels[0])
        top.plot(axes[0], b, label=labels[1])
        top.set_ylabel(f"{output} [{unit}]" if unit else output)
        top.legend(fontsize=8)
        top.grid(alpha=0.3)
        top.set_title(f"control curve of {output}")
        bottom.plot(axes[0], b - a, color="C3")
        bottom.axhline(0, color="0.5", lw=0.8)
        bottom.set_ylabel(f"{labels[1]} − {labels[0]}")
        bottom.set_xlabel(inputs[0])
        bottom.grid(alpha=0.3)
    else:
        fig = Figure(figsize=(13, 3.8))
        panels = fig.subplots(1, 3)
        span = float(np.nanmax(np.abs(b - a))) if np.isfinite(b - a).any() else 1.0
        for ax, z, title, cmap, lim in ((panels[0], a, labels[0], "viridis", None), (panels[1], b, labels[1], "viridis", None),
                                         (panels[2], b - a, f"{labels[1]} − {labels[0]}", "RdBu_r", span or 1.0)):
            kw = {"vmin": -lim, "vmax": lim} if lim else {}
            cs = ax.contourf(axes[0], axes[1], np.asarray(z).T, levels=21, cmap=cmap, **kw)
            fig.colorbar(cs, ax=ax)
            ax.set_xlabel(inputs[0])
            ax.set_ylabel(inputs[1])
            ax.set_title(f"{output}: {title}", fontsize=9)
    fig.tight_layout()
    return fig


def figure_points_surface(output: str, inputs: tuple[str, ...], axes: list[np.ndarray], z: np.ndarray,
                          marks: list[tuple[tuple[float, ...], bool]], units: Mapping[str, str] | None = None) -> Figure:
    """A submission's control curve (one input) or surface (two inputs) of ``output``, with the
    points a rubric checks marked: a circle where the check passed, a cross where it failed
    (grading feedback of free exercises). NaN (no rule fired) is left blank."""
    from workbench.report.fuzzy_plots import plot_curve, plot_surface

    units = dict(units or {})
    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.subplots()
    if len(inputs) == 1:
        plot_curve(ax, axes[0], z, inputs[0], output, units.get(output, ""), units.get(inputs[0], ""))
    else:
        plot_surface(ax, axes[0], axes[1], np.asarray(z), inputs[0], inputs[1], output, units)
    for point, passed in marks:
        xy = (point[0], point[1]) if len(inputs) == 2 else (point[0], float(np.interp(point[0], axes[0], z)))
        ax.plot(*xy, marker="o" if passed else "X", ms=9, mfc="white" if passed else "C3", mec="k", ls="none")
    if marks:
        ax.set_title(f"{ax.get_title()}; rubric points: o passed, x failed", fontsize=9)
    fig.tight_layout()
    return fig
