"""``Result.plot()``: one run at a glance (matplotlib lives in the report layer)."""

from __future__ import annotations

from typing import Any


def plot_result(result: Any, ax: Any = None) -> Any:
    """The path of ``result`` (a :class:`~workbench.results.Result`) against its reference, and
    (on a new figure) the range and heading errors and the applied commands over time. With
    ``ax`` given, only the path is drawn on it and ``ax`` is returned; else the new
    ``matplotlib.figure.Figure`` (not attached to pyplot: show it in a notebook, or save it)."""
    from matplotlib.figure import Figure

    c = result.columns
    label = f"{result.controller} on {result.scenario}"
    if ax is not None:
        _path(ax, c, label)
        return ax
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    left, mid, right = fig.subplots(1, 3)
    _path(left, c, label)
    mid.plot(c["t"], c["range_error"], label="range error ε_b [m]")
    mid.plot(c["t"], c["heading_error"], label="heading error ε_ϑ [rad]", alpha=0.7)
    mid.set(xlabel="t [s]", title="errors")
    mid.legend(fontsize="small")
    right.plot(c["t"], c["v"], label="v [m/s]")
    right.plot(c["t"], c["omega"], label="ω [rad/s]", alpha=0.7)
    right.set(xlabel="t [s]", title="applied commands")
    right.legend(fontsize="small")
    total = result.metrics.get("total_error")
    fig.suptitle(label + (f": total error {total:.3f} m" if total is not None else ""))
    return fig


def _path(ax: Any, c: dict[str, Any], label: str) -> None:
    ax.plot(c["x_ref"], c["y_ref"], "k--", lw=1, label="reference")
    ax.plot(c["x"], c["y"], lw=1.5, label=label)
    ax.plot(c["x"][:1], c["y"][:1], "o", ms=4, color="C0")
    ax.set(xlabel="x [m]", ylabel="y [m]", title="path", aspect="equal")
    ax.legend(fontsize="small")


def horizon_figure(results: dict[str, tuple[list[dict[str, Any]], float]], variants: Any) -> Any:
    """The MPC horizon study (:mod:`workbench.mpc.horizon_study`): total error against h (log
    axis) per variant, one panel per scenario, the LQR's value as a line. The y axis shows h ≥ 2
    (h = 1 is far off the scale; its values are written in the panel)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4 * len(results), 4.4), layout="constrained")
    axes = fig.subplots(1, len(results), squeeze=False)[0]
    for ax, (name, (rows, lqr)) in zip(axes, results.items()):
        shown = [lqr]
        off = []
        for i, label in enumerate(variants):
            every = sorted((r["h"], r["total_error"]) for r in rows if r["variant"] == label)
            pts = [p for p in every if p[0] >= 2]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", color=f"C{i}", label=label, ms=4,
                    ls=(0, (4, 2)) if i == 0 else "-", zorder=3 - i)
            shown += [e for _, e in pts]
            off += [f"{label}: {e:.1f}" for h, e in every if h == 1]
        ax.axhline(lqr, color="k", ls="--", lw=1, label=f"LQR (control.dlqr): {lqr:.4f}")
        lo, hi = min(shown), max(shown)
        pad = 0.08 * (hi - lo or 1.0)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set(xscale="log", xlabel="MPC horizon h [samples]", ylabel="total error [m]", title=f"scenario {name}")
        if off:
            ax.text(0.98, 0.5, "h = 1 (off scale):\n" + "\n".join(off), transform=ax.transAxes, ha="right",
                    va="center", fontsize="small")
        ax.legend(fontsize="small", loc="upper right")
    fig.suptitle("MPC total error against h; A_r = 0 with A frozen ends at the frozen-time LQR")
    return fig
