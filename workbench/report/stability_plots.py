"""Figures of the frozen-time stability analysis, drawn from its CSV only (:mod:`workbench.stability`).

Plot functions take an ``ax`` and return the artists they drew (python-control's convention);
:func:`stability_figure` composes them into one PNG. Matplotlib is used through
:class:`matplotlib.figure.Figure` (no pyplot state), so nothing is ever shown.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes

Table = dict[str, np.ndarray]


def read_table(path: str | Path) -> Table:
    """The stability CSV as arrays (flags as bool, the rest as float)."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    out: Table = {}
    for name in (rows[0].keys() if rows else []):
        values = [r[name] for r in rows]
        if values and values[0] in ("True", "False"):
            out[name] = np.array([v == "True" for v in values])
        else:
            out[name] = np.array([float(v) for v in values])
    return out


def _spans(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Time intervals [t_i − Ts/2, t_j + Ts/2] of consecutive True samples."""
    half = 0.5 * (t[1] - t[0]) if len(t) > 1 else 0.05
    out, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        if start is not None and (not m or i == len(mask) - 1):
            end = i if m else i - 1
            out.append((float(t[start] - half), float(t[end] + half)))
            start = None
    return out


def plot_spectral_radius(ax: Axes, table: Table, label: str | None = None) -> list[Any]:
    """Spectral radius of the frozen-time closed loop against t, the unit line, steps with
    ρ ≥ 1 marked, and shaded where (A(k), B(k)) is not controllable."""
    t, rho = table["t"], table["spectral_radius"]
    handles: list[Any] = [*ax.plot(t, rho, lw=1.2, label=label or "spectral radius ρ(A − BK)")]
    handles.append(ax.axhline(1.0, color="k", lw=0.8, ls="--", label="ρ = 1"))
    bad = table["unstable"].astype(bool)
    if bad.any():
        handles.append(ax.scatter(t[bad], rho[bad], s=12, color="tab:red", zorder=3, label="ρ ≥ 1"))
    for i, (a, b) in enumerate(_spans(t, ~table["controllable"].astype(bool)) if "controllable" in table else []):
        handles.append(ax.axvspan(a, b, color="tab:orange", alpha=0.3, label="not controllable" if i == 0 else None))
    if float(np.max(rho)) > 10.0:
        ax.set_yscale("log")
    rough = ~table["differentiable"].astype(bool) if "differentiable" in table else np.zeros(len(t), bool)
    if rough.any():
        handles.append(ax.scatter(t[rough], rho[rough], s=14, marker="x", color="k", zorder=4,
                                  label="law not differentiable (poles not meaningful)"))
    if rough.mean() > 0.1 if rough.size else False:
        handles.append(ax.text(0.5, 0.5, f"law not differentiable at the linearisation point\nat {int(rough.sum())} of {len(t)} steps:\n"
                               "no linearisation, poles not meaningful", transform=ax.transAxes, ha="center",
                               va="center", fontsize="small", bbox={"facecolor": "white", "alpha": 0.8}))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("spectral radius [-]")
    ax.legend(loc="best", fontsize="small")
    return handles


def plot_poles(ax: Axes, table: Table) -> list[Any]:
    """The closed-loop poles of every step in the complex plane, coloured by t, with the unit circle."""
    phi = np.linspace(0.0, 2.0 * np.pi, 361)
    handles: list[Any] = [*ax.plot(np.cos(phi), np.sin(phi), color="k", lw=0.8)]
    t = table["t"]
    re = np.concatenate([table[f"pole{i}_re"] for i in (1, 2, 3)])
    im = np.concatenate([table[f"pole{i}_im"] for i in (1, 2, 3)])
    sc = ax.scatter(re, im, c=np.tile(t, 3), s=6, cmap="viridis")
    handles.append(sc)
    handles.append(ax.figure.colorbar(sc, ax=ax, label="t [s]"))
    ax.set_aspect("equal")
    lim = min(max(1.1, float(np.max(np.abs(np.concatenate((re, im))))) * 1.05), 2.5)
    outside = int(np.sum(np.maximum(np.abs(re), np.abs(im)) > lim))
    if outside:
        handles.append(ax.text(0.02, 0.02, f"{outside} of {re.size} poles outside the view", transform=ax.transAxes,
                               fontsize="small"))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("Re z [-]")
    ax.set_ylabel("Im z [-]")
    return handles


def stability_figure(csv_path: str | Path, png_path: str | Path, title: str = "", note: str = "",
                     svg: bool = True) -> Path:
    """Draw the two panels from ``csv_path`` and save them as ``png_path`` (and its ``.svg``).

    ``note`` is printed inside the figure, under the title, in a red-edged box: what the figure
    is not (e.g. "not a stability verdict" for a law without a linearisation at zero error), so
    the figure cannot be read without it."""
    table = read_table(csv_path)
    from workbench.report.audit import save_figure
    from workbench.report.figures import new_figure

    top = 0.35 + (0.3 if title else 0.0) + (0.17 * (note.count("\n") + 1) + 0.1 if note else 0.0)
    fig = new_figure(11, 4.2 + top - 0.35, top=top)
    ax_rho, ax_poles = fig.subplots(1, 2, width_ratios=[1.7, 1], gridspec_kw={"wspace": 0.25})
    plot_spectral_radius(ax_rho, table, None if "controllable" in table else "spectral radius ρ(∂F/∂e) along the run")
    plot_poles(ax_poles, table)
    if title:
        fig.suptitle(title, fontsize=10, y=1 - 0.12 / fig.get_figheight())
    if note:
        fig.text(0.5, 1 - (0.42 if title else 0.12) / fig.get_figheight(), note, ha="center", va="top", fontsize=8.5,
                 color="darkred", bbox={"facecolor": "#fff4f4", "edgecolor": "darkred", "boxstyle": "round,pad=0.3"})
    png_path = Path(png_path)
    save_figure(fig, png_path, svg=svg)
    return png_path
