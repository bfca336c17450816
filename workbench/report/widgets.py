"""Interactive parts of a report page (the run player, the rule and surface viewer): each is a
:class:`Widget`, an HTML element that carries its own data as JSON, plus the script it needs.

Everything is embedded in the page: the scripts are read from ``workbench/report/static/`` and
written inline once per page, the data sits in ``<script type="application/json">`` blocks, so a
page opens from disk with no server and no network. In the Markdown of a report a widget stands as
a marker paragraph (:attr:`Widget.marker`); :func:`plain` puts the widget's sentence in its place
for ``report.md``, :func:`embed` the element itself for the HTML page.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

STATIC = Path(__file__).resolve().parent / "static"

#: matches a rendered marker paragraph: <p>@@widget:ID@@</p>
_MARKER = re.compile(r"<p>@@widget:([a-z0-9_-]+)@@</p>")


@dataclass(frozen=True)
class Widget:
    """One interactive element of a page: ``html`` (data included), the static ``scripts`` it
    needs, and the ``text`` that stands for it in Markdown."""

    id: str
    html: str
    scripts: tuple[str, ...]
    text: str

    @property
    def marker(self) -> str:
        """The Markdown paragraph that marks where the widget goes."""
        return f"@@widget:{self.id}@@"


def asset(name: str) -> str:
    """The text of a static file (``player.js``, ``viewer.js``, ``live.js``, ``widgets.css``), read
    each time (a few tens of kB), so a warm ``--serve`` process embeds the scripts as they are now."""
    return (STATIC / name).read_text(encoding="utf-8")


def numbers(values: Iterable[float], fmt: str = "%.10g") -> str:
    """A JSON array of floats written with ``fmt`` (NaN and infinities as null).

    Examples
    --------
    >>> numbers([0.1, float("nan"), 2.0])
    '[0.1,null,2]'
    """
    return "[" + ",".join(fmt % v if math.isfinite(v) else "null" for v in map(float, values)) + "]"


def data_block(payload: dict[str, Any], raw: dict[str, str] | None = None) -> str:
    """``payload`` as a ``<script type="application/json">`` block. ``raw`` maps further top-level
    keys to JSON text written as is (long number arrays from :func:`numbers`). ``<`` is written as
    \\u003c, so no user text (a label, a term name) can close the block.

    Examples
    --------
    >>> data_block({"name": "</script>"}, {"x": "[1,2]"})
    '<script type="application/json" class="wb-data">{"name":"\\\\u003c/script>","x":[1,2]}</script>'
    """
    parts = [f"{json.dumps(k)}:{json.dumps(v, ensure_ascii=False, allow_nan=False, separators=(',', ':'))}"
             for k, v in payload.items()]
    parts += [f"{json.dumps(k)}:{v}" for k, v in (raw or {}).items()]
    text = ("{" + ",".join(parts) + "}").replace("<", "\\u003c")
    return '<script type="application/json" class="wb-data">' + text + "</script>"


def plain(md: str, widgets: Sequence[Widget]) -> str:
    """``md`` with each widget's marker replaced by its sentence (for ``report.md``)."""
    for w in widgets:
        md = md.replace(w.marker, w.text)
    return md


def embed(body: str, widgets: Sequence[Widget]) -> tuple[str, str]:
    """(body, scripts): the rendered HTML ``body`` with each marker paragraph replaced by its widget,
    and the ``<style>``/``<script>`` elements the widgets used need (each once)."""
    by_id = {w.id: w for w in widgets}
    used: list[Widget] = []

    def put(m: re.Match[str]) -> str:
        w = by_id.get(m.group(1))
        if w is None:
            return m.group(0)
        used.append(w)
        return w.html

    body = _MARKER.sub(put, body)
    if not used:
        return body, ""
    names = list(dict.fromkeys(s for w in used for s in w.scripts))
    tags = [f"<style>{asset('widgets.css')}</style>"] + [f"<script>{asset(n)}</script>" for n in names]
    return body, "\n".join(tags)
