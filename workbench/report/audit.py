"""Every report figure is saved through :func:`save_figure`: a high-resolution PNG (and an SVG
with real text), after a layout audit of the drawn figure.

The audit looks at what a reader sees, in display pixels of the drawn figure:

- **axes**: each visible axes' x and y labels, title, legend entries and whether it shows any
  data (an empty axes is a problem), and the figure-level texts (suptitle, notes);
- **overlaps**: any two visible, non-empty texts (titles, axis labels, tick labels, legends,
  annotations, figure texts) whose boxes intersect;
- **outside**: a text or legend that is not wholly inside the figure (it would be cut off).

The result is written into the PNG itself (text chunk ``workbench-audit``, JSON), so a figure
copied from a previous report keeps its audit, and the tests read the generated report's PNGs
to check, for instance, that no axis lacks a unit.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

#: PNG resolution [dots per inch]: an 8-inch figure is 1600 px wide, sharp at twice the CSS width.
DPI = 200

#: Name of the PNG text chunk that holds the audit.
AUDIT_KEY = "workbench-audit"


def _texts(fig: Any) -> list[tuple[str, Any]]:
    """(kind, Text) of every visible, non-empty text of the figure, legends as one box each."""
    out: list[tuple[str, Any]] = []

    def add(kind: str, t: Any) -> None:
        if t is not None and t.get_visible() and t.get_text().strip():
            out.append((kind, t))

    for t in fig.texts:
        add("suptitle" if t is getattr(fig, "_suptitle", None) else "figure text", t)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for t in (ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label):
            add("axis label" if t in (ax.xaxis.label, ax.yaxis.label) else "title", t)
        for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            lo, hi = min(lo, hi), max(lo, hi)
            for tick in axis.get_major_ticks():
                loc = tick.get_loc()
                if loc is None or not (lo - 1e-9 * abs(hi - lo) <= loc <= hi + 1e-9 * abs(hi - lo)):
                    continue
                for label in (tick.label1, tick.label2):
                    if label.get_visible():
                        add("tick label", label)
        for t in ax.texts:
            add("text", t)
    return out


def _legends(fig: Any) -> list[Any]:
    found = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return found + list(fig.legends)


def _has_data(ax: Any) -> bool:
    return bool(ax.lines or ax.collections or ax.images or ax.patches or ax.texts or ax.tables)


def audit(fig: Any, renderer: Any) -> dict[str, Any]:
    """The layout audit of a drawn figure (see the module docstring)."""
    width, height = fig.bbox.width, fig.bbox.height
    axes = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        colorbar = getattr(ax, "_colorbar", None) is not None
        legend = ax.get_legend()
        axes.append({"xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(), "title": ax.get_title(),
                     "colorbar": colorbar, "has_data": colorbar or _has_data(ax), "axis_on": bool(ax.axison),
                     "legend": [t.get_text() for t in legend.get_texts()] if legend is not None else []})
    boxes = []
    for kind, t in _texts(fig):
        bb = t.get_window_extent(renderer)
        boxes.append((kind, t.get_text().strip(), bb))
    legend_boxes = [("legend", "legend", lg.get_window_extent(renderer)) for lg in _legends(fig)]
    problems = []
    for kind, text, bb in boxes + legend_boxes:
        if bb.x0 < -0.5 or bb.y0 < -0.5 or bb.x1 > width + 0.5 or bb.y1 > height + 0.5:
            problems.append(f"{kind} '{text[:40]}' is not wholly inside the figure")
    for i, (k1, t1, b1) in enumerate(boxes):
        for k2, t2, b2 in boxes[i + 1:]:
            w = min(b1.x1, b2.x1) - max(b1.x0, b2.x0)
            h = min(b1.y1, b2.y1) - max(b1.y0, b2.y0)
            if w > 1.0 and h > 1.0:
                problems.append(f"{k1} '{t1[:40]}' overlaps {k2} '{t2[:40]}'")
    for _, t1, b1 in legend_boxes:
        for k2, t2, b2 in boxes:
            if k2 in ("text", "title", "axis label", "suptitle", "figure text"):
                w = min(b1.x1, b2.x1) - max(b1.x0, b2.x0)
                h = min(b1.y1, b2.y1) - max(b1.y0, b2.y0)
                if w > 1.0 and h > 1.0:
                    problems.append(f"legend overlaps {k2} '{t2[:40]}'")
    for a in axes:
        if not a["has_data"]:
            problems.append(f"axes '{a['title'] or a['ylabel']}' shows no data")
    return {"width_px": int(round(width)), "height_px": int(round(height)), "dpi": fig.dpi, "axes": axes,
            "texts": [t.get_text() for t in fig.texts if t.get_visible()], "problems": problems}


def save_figure(fig: Any, png: Path, svg: bool = True) -> dict[str, Any]:
    """Draw ``fig`` at :data:`DPI`, audit it, write ``png`` (audit in its metadata) and, with
    ``svg``, the same figure as ``png.with_suffix('.svg')`` with text kept as text. Returns the
    audit. Both files are written atomically."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image
    from PIL.PngImagePlugin import PngInfo

    from workbench.files import write_atomic

    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.set_dpi(DPI)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    result = audit(fig, canvas.get_renderer())
    image = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    info = PngInfo()
    info.add_text(AUDIT_KEY, json.dumps(result, sort_keys=True))
    info.add_text("Software", f"matplotlib {matplotlib.__version__}")
    write_atomic(png, lambda fh: image.convert("RGB").save(fh, format="PNG", pnginfo=info, dpi=(DPI, DPI)), mode="wb")
    if svg:
        with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "workbench"}):
            write_atomic(png.with_suffix(".svg"), lambda fh: fig.savefig(fh, format="svg", metadata={"Date": None}),
                         mode="wb")
    return result


def read_audit(png: Path) -> dict[str, Any]:
    """The audit stored in a PNG written by :func:`save_figure` (empty if it has none)."""
    from PIL import Image

    with Image.open(png) as im:
        text = im.info.get(AUDIT_KEY) if hasattr(im, "info") else None
    return json.loads(text) if text else {}
