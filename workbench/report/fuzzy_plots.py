"""Figures of a fuzzy rule base: memberships (paper Figs. 5-8), control curves and surfaces,
rule matrices and a rule-firing view like MATLAB's rule viewer.

Plot functions take an ``ax`` and return their artists; :func:`write_figures` draws every
figure of a :class:`~workbench.fuzzy.inspection.FigureData` into PNG files.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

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


def figure_makers(data: Any, units: dict[str, str] | None = None) -> list[tuple[tuple[str, ...], Callable[[], Any], Any]]:
    """(name parts, maker, what it shows) of every figure of ``data`` (a FigureData): the parts
    (rule base, kind, variable) make its file name through a :class:`~workbench.files.FileNames`;
    ``maker()``
    draws the figure; what it shows (arrays and names) keys it in a report. ``units`` (variable
    name → unit) labels the axes of control curves and surfaces (default: the units of
    ``data.variables``). Figures use fixed margins and no pyplot state (see :func:`figures.new_figure`)."""
    from workbench.report.figures import new_figure

    units = dict(units) if units is not None else {v["name"]: v["unit"] for v in data.variables}
    out: list[tuple[tuple[str, ...], Callable[[], Any], Any]] = []

    def membership(v: dict[str, Any]) -> Any:
        window = crowded_window(v["x"], v["terms"])
        if window is None:
            fig = new_figure(7, 3.4, top=0.4)
            ax = fig.subplots()
            plot_memberships(ax, v["x"], v["terms"], v["name"], v["unit"])
            ax.set_title(f"membership functions of {v['name']}", fontsize=10)
            return fig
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
        return fig

    def curve(c: dict[str, Any]) -> Any:
        if len(c["inputs"]) == 1:
            fig = new_figure(6, 3.4, top=0.4)
            plot_curve(fig.subplots(), c["axes"][0], c["values"], c["inputs"][0], c["output"], c["unit"],
                       units.get(c["inputs"][0], ""))
            return fig
        fig = new_figure(6.4, 4.2, top=0.4, right=0.2)
        plot_surface(fig.subplots(), c["axes"][0], c["axes"][1], c["values"], c["inputs"][0], c["inputs"][1],
                     c["output"], {**units, c["output"]: c["unit"]})
        return fig

    def matrix(m: dict[str, Any]) -> Any:
        fig = new_figure(6, 4.5, left=0.9, top=0.4)
        plot_rule_matrix(fig.subplots(), m["row_terms"], m["col_terms"], m["cells"], m["rows"], m["cols"], m["output"])
        return fig

    def rule_table(table: dict[str, Any]) -> Any:
        rows = table["rows"]
        fig = new_figure(min(2.0 + 1.1 * len(table["columns"]), 16), 1.0 + 0.25 * len(rows), left=0.9, top=0.4)
        plot_rule_table(fig.subplots(), table["columns"], rows)
        return fig

    def firing(f: dict[str, Any]) -> Any:
        if "grid" not in f:   # a Sugeno output: the activations alone
            fig = new_figure(6, 3.6, left=1.6, top=0.4)
            ax = fig.subplots()
            plot_activations(ax, f["rules"])
            ax.set_title(f"rule activations, {f['output']} = {f['value']:.4g}", fontsize=9)
            return fig
        fig = new_figure(10, 3.6, left=1.6, top=0.4)
        a1, a2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 2], "wspace": 0.35})
        plot_activations(a1, f["rules"])
        at = ", ".join(f"{k} = {v:.4g}" for k, v in f["at"].items())
        a1.set_title(f"rule activations at {at}", fontsize=9)
        plot_firing(a2, f["x"], f["terms"], f["grid"], f["set"], f["value"], f["output"], f["unit"])
        a2.set_title(f"aggregated {f['output']} set and its defuzzified value", fontsize=9)
        return fig

    from functools import partial

    for v in data.variables:
        out.append(((data.name, f"mf_{v['kind']}", v["name"]), partial(membership, v), v))
    for c in data.curves:
        out.append(((data.name, "curve", c["output"]), partial(curve, c), (c, units)))
    for m in data.matrices:
        out.append(((data.name, "rules", m["output"]), partial(matrix, m), m))
    table = getattr(data, "rule_table", None)
    if table and table.get("rows"):
        out.append(((data.name, "rules"), partial(rule_table, table), table))
    for f in data.firing:
        out.append(((data.name, "firing", f["output"]), partial(firing, f), f))
    return out


def write_figures(data: Any, out: Path, svg: bool = False, units: dict[str, str] | None = None,
                  names: Any = None, owner: str = "") -> list[Path]:
    """Draw every figure of ``data`` (a FigureData, see :func:`figure_makers`) as PNG (and SVG)
    files in ``out`` through :func:`workbench.report.audit.save_figure`; returns the PNG paths.
    File names are made of the rule base's and the variables' names through ``names`` (the
    :class:`~workbench.files.FileNames` of ``out``; ``owner`` tells rule bases of the same name
    apart), so they are safe and never collide."""
    from workbench.files import FileNames
    from workbench.report.audit import save_figure

    names = names if names is not None else FileNames()
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for parts, make, _ in figure_makers(data, units):
        path = out / f"{names(*parts, owner=owner)}.png"
        save_figure(make(), path, svg=svg)
        paths.append(path)
    return paths


def digest(obj: Any) -> str:
    """SHA-256 of what a figure shows: arrays by dtype, shape and bytes; mappings, sequences and
    plain values by their items and reprs (for an artifact key).

    Examples
    --------
    >>> digest({"x": np.arange(3.0)}) == digest({"x": np.arange(3.0)}), digest([1]) == digest([2])
    (True, False)
    """
    import hashlib

    h = hashlib.sha256()

    def feed(o: Any) -> None:
        if isinstance(o, np.ndarray):
            h.update(f"a{o.dtype}{o.shape}".encode())
            h.update(np.ascontiguousarray(o).tobytes())
        elif isinstance(o, dict):
            h.update(b"{")
            for k in o:
                feed(k)
                feed(o[k])
            h.update(b"}")
        elif isinstance(o, (list, tuple)):
            h.update(b"[")
            for item in o:
                feed(item)
            h.update(b"]")
        else:
            h.update(repr(o).encode())
            h.update(b";")

    feed(obj)
    return h.hexdigest()


def _drawn(make: Callable[[], Any], folder: Path, name: str) -> list[str]:
    from workbench.report.figures import save

    return save(make(), folder, name)


def report_figures(art: Any, folder: Path, rb: Any, wanted: list[str], names: Any, owner: str) -> list[str]:
    """The membership (``membership`` in ``wanted``) and control-curve/surface, rule-matrix and
    rule-table (``control_surfaces``) figures of ``rb`` in a report, each its own artifact keyed by
    what it shows: editing one term redraws that variable's figure and the curves, not the rest.
    File names come from ``names`` (the report's :class:`~workbench.files.FileNames`; ``owner``,
    the rule base's path, tells rule bases of the same name apart)."""
    from functools import partial

    from workbench.fuzzy.inspection import figure_data
    from workbench.report.figures import saved

    data = figure_data(rb)
    if "membership" not in wanted:
        data.variables = []
    if "control_surfaces" not in wanted:
        data.curves, data.matrices = [], []
    data.firing = []
    units = {**{n: v.unit for n, v in rb.inputs.items()}, **{n: v.unit for n, v in rb.outputs.items()}}
    files: list[str] = []
    for parts, make, shows in figure_makers(data, units):
        name = names(*parts, owner=owner)
        key = art.key("fuzzy_figure", name, digest(shows))
        files += art.make(f"fuzzy_{name}", key, partial(_drawn, make, folder, name), saved(name))
    return files
