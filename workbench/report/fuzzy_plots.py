"""Figures of a fuzzy rule base: memberships (paper Figs. 5-8), control curves and surfaces,
rule matrices and a rule-firing view like MATLAB's rule viewer.

Plot functions take an ``ax`` and return their artists; :func:`write_figures` draws every
figure of a :class:`~workbench.fuzzy.inspection.FigureData` into PNG files.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def plot_memberships(ax: Any, x: np.ndarray, terms: dict[str, np.ndarray], name: str, unit: str = "",
                     window: tuple[float, float] | None = None) -> list[Any]:
    """Every term's membership function over the sampled universe (or the x ``window`` of it);
    returns the lines. Each term is named at its peak when the peak lies in view, once, at a
    height staggered from its neighbours' so close peaks keep readable names."""
    lines = []
    lo, hi = window if window is not None else (float(x[0]), float(x[-1]))
    shown: list[float] = []
    for i, (tname, mf) in enumerate(terms.items()):
        (line,) = ax.plot(x, mf, label=tname, lw=1.4, ls=("-", "--", "-.", ":")[i % 4])
        k = int(np.argmax(mf))
        if lo <= x[k] <= hi:
            crowded = any(abs(x[k] - p) < 0.08 * (hi - lo) for p in shown)
            ax.annotate(tname, (x[k], min(1.0, mf[k]) + (0.12 if crowded else 0.03)), ha="center", fontsize=8,
                        color=line.get_color(), annotation_clip=True)
            shown.append(float(x[k]))
        lines.append(line)
    ax.set_xlabel(f"{name} [{unit}]" if unit else f"{name} [-]")
    ax.set_ylabel("membership μ [-]")
    ax.set_ylim(-0.02, 1.22)
    if window is not None:
        ax.set_xlim(lo, hi)
    ax.grid(alpha=0.3)
    return lines


def plot_curve(ax: Any, x: np.ndarray, y: np.ndarray, xname: str, yname: str, unit: str = "",
               xunit: str = "") -> list[Any]:
    """A single-input control curve; returns the line."""
    lines = ax.plot(x, y, color="C0")
    ax.set_xlabel(f"{xname} [{xunit}]" if xunit else f"{xname} [-]")
    ax.set_ylabel(f"{yname} [{unit}]" if unit else yname)
    ax.set_title(f"control curve of {yname}")
    ax.grid(alpha=0.3)
    return list(lines)


def _with_unit(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else f"{name} [-]"


def plot_surface(ax: Any, x: np.ndarray, y: np.ndarray, z: np.ndarray, xname: str, yname: str, zname: str,
                 units: dict[str, str] | None = None) -> Any:
    """A two-input control surface as filled contours (NaN where no rule fires); returns the contour set."""
    units = units or {}
    cs = ax.contourf(x, y, z.T, levels=21, cmap="viridis")
    ax.figure.colorbar(cs, ax=ax, label=_with_unit(zname, units.get(zname, "")))
    ax.set_xlabel(_with_unit(xname, units.get(xname, "")))
    ax.set_ylabel(_with_unit(yname, units.get(yname, "")))
    ax.set_title(f"control surface of {zname}")
    return cs


def plot_rule_matrix(ax: Any, row_terms: tuple[str, ...], col_terms: tuple[str, ...], cells: dict[tuple[int, int], str],
                     rows: str, cols: str, output: str) -> list[Any]:
    """The rule matrix of a two-input system (output term per input-term pair); returns the texts."""
    ax.set_xlim(-0.5, len(col_terms) - 0.5)
    ax.set_ylim(len(row_terms) - 0.5, -0.5)
    ax.set_xticks(range(len(col_terms)), col_terms)
    ax.set_yticks(range(len(row_terms)), row_terms)
    ax.set_xlabel(f"{cols} [term]")
    ax.set_ylabel(f"{rows} [term]")
    ax.set_title(f"rules for {output}")
    texts = []
    for (i, j), term in cells.items():
        texts.append(ax.text(j, i, term, ha="center", va="center", fontsize=9))
    ax.grid(alpha=0.3)
    return texts


def plot_firing(ax: Any, x: np.ndarray, terms: dict[str, np.ndarray], grid: np.ndarray, agg: np.ndarray,
                value: float, output: str, unit: str = "") -> list[Any]:
    """Output terms, the aggregated output set and its defuzzified value; returns the artists."""
    artists = [ax.plot(x, mf, color="0.7", lw=0.8)[0] for mf in terms.values()]
    artists.append(ax.fill_between(grid, agg, color="C1", alpha=0.5, label="aggregated set"))
    if np.isfinite(value):
        artists.append(ax.axvline(value, color="C3", label=f"crisp {value:.4g}"))
    ax.set_xlabel(f"{output} [{unit}]" if unit else f"{output} [-]")
    ax.set_ylabel("membership μ [-]")
    ax.legend(fontsize=8)
    return artists


def plot_activations(ax: Any, rules: list[tuple[str, float]]) -> Any:
    """Horizontal bars: activation of every rule; returns the bar container."""
    labels = [r for r, _ in rules]
    bars = ax.barh(range(len(rules)), [a for _, a in rules], color="C0")
    ax.set_yticks(range(len(rules)), labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, 1)
    ax.set_xlabel("activation [-]")
    return bars


def plot_rule_table(ax: Any, columns: list[str], rows: list[tuple[str, list[str], str]]) -> Any:
    """Every rule as a row: the term of each variable it reads or concludes (blank when it does
    not), its weight, and OR where its clauses are joined by or; returns the table."""
    ax.axis("off")
    labels = [f"{label} ({join})" if join == "or" else label for label, _, join in rows]
    table = ax.table(cellText=[cells for _, cells, _ in rows] or [[""] * len(columns)], colLabels=columns,
                     rowLabels=labels or [""], loc="upper center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    ax.set_title("rules (a row per rule: the term each variable is, blank where unused)", fontsize=9)
    return table


def crowded_window(x: np.ndarray, terms: dict[str, np.ndarray]) -> tuple[float, float] | None:
    """An x range to zoom into when all term peaks but the last sit in less than a quarter of
    the universe (as the range error's Z, VN, N, M do inside 0-0.05 m of 0-1 m), else None."""
    peaks = sorted(float(x[int(np.argmax(mf))]) for mf in terms.values())
    if len(peaks) < 3:
        return None
    span = float(x[-1] - x[0])
    inner = peaks[-2] - peaks[0]
    if inner > 0.25 * span:
        return None
    return peaks[0] - 0.1 * inner, peaks[-2] + 0.6 * inner


def write_figures(data: Any, out: Path, svg: bool = False, units: dict[str, str] | None = None,
                  names: Any = None, owner: str = "") -> list[Path]:
    """Draw every figure of ``data`` (a FigureData) as PNG (and SVG) files in ``out``; returns the
    PNG paths. ``units`` (variable name → unit) labels the axes of control curves and surfaces
    (default: the units of ``data.variables``). Figures use fixed margins and no pyplot state
    (see :func:`figures.new_figure`) and are saved through :func:`workbench.report.audit.save_figure`.
    File names are made of the rule base's and the variables' names through ``names`` (the
    :class:`~workbench.files.FileNames` of ``out``; ``owner`` tells rule bases of the same name
    apart), so they are safe and never collide."""
    from workbench.files import FileNames
    from workbench.report.audit import save_figure
    from workbench.report.figures import new_figure

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    units = dict(units) if units is not None else {v["name"]: v["unit"] for v in data.variables}

    names = names if names is not None else FileNames()

    def save(fig: Any, kind: str, variable: str = "") -> None:
        parts = (data.name, kind, variable) if variable else (data.name, kind)
        path = out / f"{names(*parts, owner=owner)}.png"
        save_figure(fig, path, svg=svg)
        paths.append(path)

    for v in data.variables:
        window = crowded_window(v["x"], v["terms"])
        if window is None:
            fig = new_figure(7, 3.4, top=0.4)
            ax = fig.subplots()
            plot_memberships(ax, v["x"], v["terms"], v["name"], v["unit"])
            ax.set_title(f"membership functions of {v['name']}", fontsize=10)
        else:
            fig = new_figure(10, 3.6, top=0.45)
            full, zoom = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1], "wspace": 0.25})
            plot_memberships(full, v["x"], v["terms"], v["name"], v["unit"], window=(window[1], float(v["x"][-1])))
            full.set_xlim(float(v["x"][0]), float(v["x"][-1]))
            full.axvspan(window[0], window[1], color="0.85", zorder=0, label="zoomed at right")
            full.legend(fontsize=7, loc="center right", framealpha=0.9)
            full.set_title("whole universe", fontsize=9)
            plot_memberships(zoom, v["x"], v["terms"], v["name"], v["unit"], window=window)
            zoom.set_title(f"zoom: {window[0]:.3g} to {window[1]:.3g} {v['unit']}".rstrip(), fontsize=9)
            fig.suptitle(f"membership functions of {v['name']}", fontsize=10)
        save(fig, f"mf_{v['kind']}", v["name"])
    for c in data.curves:
        if len(c["inputs"]) == 1:
            fig = new_figure(6, 3.4, top=0.4)
            plot_curve(fig.subplots(), c["axes"][0], c["values"], c["inputs"][0], c["output"], c["unit"],
                       units.get(c["inputs"][0], ""))
        else:
            fig = new_figure(6.4, 4.2, top=0.4, right=0.2)
            plot_surface(fig.subplots(), c["axes"][0], c["axes"][1], c["values"], c["inputs"][0], c["inputs"][1],
                         c["output"], {**units, c["output"]: c["unit"]})
        save(fig, "curve", c["output"])
    for m in data.matrices:
        fig = new_figure(6, 4.5, left=0.9, top=0.4)
        plot_rule_matrix(fig.subplots(), m["row_terms"], m["col_terms"], m["cells"], m["rows"], m["cols"], m["output"])
        save(fig, "rules", m["output"])
    table = getattr(data, "rule_table", None)
    if table and table.get("rows"):
        rows = table["rows"]
        fig = new_figure(min(2.0 + 1.1 * len(table["columns"]), 16), 1.0 + 0.25 * len(rows), left=0.9, top=0.4)
        plot_rule_table(fig.subplots(), table["columns"], rows)
        save(fig, "rules")
    for f in data.firing:
        if "grid" not in f:   # a Sugeno output: the activations alone
            fig = new_figure(6, 3.6, left=1.6, top=0.4)
            ax = fig.subplots()
            plot_activations(ax, f["rules"])
            ax.set_title(f"rule activations, {f['output']} = {f['value']:.4g}", fontsize=9)
            save(fig, "firing", f["output"])
            continue
        fig = new_figure(10, 3.6, left=1.6, top=0.4)
        a1, a2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 2], "wspace": 0.35})
        plot_activations(a1, f["rules"])
        at = ", ".join(f"{k} = {v:.4g}" for k, v in f["at"].items())
        a1.set_title(f"rule activations at {at}", fontsize=9)
        plot_firing(a2, f["x"], f["terms"], f["grid"], f["set"], f["value"], f["output"], f["unit"])
        a2.set_title(f"aggregated {f['output']} set and its defuzzified value", fontsize=9)
        save(fig, "firing", f["output"])
    return paths
