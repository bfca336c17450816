"""The run player of a report: one per scenario, every controller's run overlaid, animated in the
page by ``static/player.js`` from data embedded in it (no network).

What it draws at frame k, all from row k of the run's rows of ``steps.csv`` (the numbers are
written with the CSV's own 10 significant digits, so the page and the file hold the same values):
each robot to scale at (x, y, θ) — body D × D, wheels 2κ long at ±D/2 (the scenario's robot) —
its trail up to k, its error vector to the reference point (x_ref, y_ref), the reference path
dashed with the cusps of the reference marked (|v_r| minima, as in the report text), and beside
it v and ω commanded (thin) and applied after Eqs. 9–10 (thick) against ±S_max and ±Ω_max.

A long run is decimated to at most :data:`MAX_FRAMES` frames (every s-th sample, the last one
kept) and the player says so; ``steps.csv`` keeps every sample.
"""

from __future__ import annotations

import html
import math
from typing import TYPE_CHECKING, Any, Mapping, Sequence

from workbench.report.widgets import Widget, data_block, numbers

if TYPE_CHECKING:
    import pandas as pd

#: Largest number of frames embedded per run (a 30 s run at Ts = 0.01 s is 3001 samples).
MAX_FRAMES = 3001

#: matplotlib's default colour cycle, so a controller has the colour of its lines in the figures.
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")

#: columns of steps.csv the player reads, per run.
COLUMNS = ("x", "y", "theta", "x_ref", "y_ref", "v_cmd", "omega_cmd", "v", "omega", "range_error")


def frame_index(samples: int, max_frames: int = MAX_FRAMES) -> list[int]:
    """Row numbers shown as frames: all of them, or every s-th and the last for a long run.

    Examples
    --------
    >>> frame_index(5, 10)
    [0, 1, 2, 3, 4]
    >>> frame_index(10, 4)
    [0, 3, 6, 9]
    """
    if samples <= max_frames:
        return list(range(samples))
    stride = math.ceil((samples - 1) / (max_frames - 1))
    out = list(range(0, samples, stride))
    if out[-1] != samples - 1:
        out.append(samples - 1)
    return out


def player_data(steps: "pd.DataFrame", names: Mapping[str, str], robot: Any, cusps: Sequence[float],
                max_frames: int = MAX_FRAMES) -> tuple[dict[str, Any], dict[str, str]]:
    """(payload, raw arrays) of the player of one scenario's ``steps`` (all its controllers)."""
    import numpy as np

    who = steps["controller"].astype(str).to_numpy()
    labels = list(dict.fromkeys(who))
    rows = {lab: np.flatnonzero(who == lab) for lab in labels}     # row numbers, not copies of the frame
    samples = min(len(r) for r in rows.values())
    idx = frame_index(samples, max_frames)
    values: dict[str, Any] = {}

    def column(lab: str, col: str) -> Any:       # one run's column, read once per call of this function
        if col not in values:
            values[col] = steps[col].to_numpy(dtype=float)
        return values[col][rows[lab]]

    t = column(labels[0], "t")[:samples]
    raw = {"t": numbers(t[idx]), "index": "[" + ",".join(map(str, idx)) + "]"}
    runs = []
    for i, lab in enumerate(labels):
        runs.append({"label": lab, "name": names.get(lab, lab), "colour": COLOURS[i % len(COLOURS)]})
    cusp_points = []
    x_ref, y_ref = column(labels[0], "x_ref"), column(labels[0], "y_ref")
    for c in cusps:
        k = int(np.argmin(np.abs(t - c)))
        cusp_points.append({"t": float(c), "x": float(x_ref[k]), "y": float(y_ref[k])})
    note = (f"All {samples} samples are frames." if len(idx) == samples else
            f"A long run: one frame every {idx[1] - idx[0]} samples ({len(idx)} of {samples}, the last one kept) is "
            "embedded, to keep the page light; steps.csv holds all of them.")
    payload = {"frames": len(idx), "samples": samples, "note": note, "cusps": cusp_points,
               "robot": {"axle_length": robot.axle_length, "wheel_radius": robot.wheel_radius,
                         "s_max": robot.s_max, "omega_max": robot.omega_max}}
    raw["reference"] = '{"x":' + numbers(x_ref[:samples]) + ',"y":' + numbers(y_ref[:samples]) + "}"
    body = [_run_text(run, [column(run["label"], col)[:samples][idx] for col in COLUMNS]) for run in runs]
    raw["runs"] = "[" + ",".join(body) + "]"
    return payload, raw


#: The JSON text of runs embedded before, by the SHA-256 of what it is written from (a warm
#: process writes the same unchanged runs into page after page; formatting them is most of the
#: player's time). At most 256 kept.
_TEXT: dict[str, str] = {}


def _run_text(run: dict[str, Any], columns: list[Any]) -> str:
    """One run's JSON object: its label, name and colour, and its :data:`COLUMNS` (``columns``, at the frames shown)."""
    import hashlib

    import numpy as np

    columns = [np.ascontiguousarray(c, dtype=float) for c in columns]
    digest = hashlib.sha256(_json(run).encode())
    for c in columns:
        digest.update(c.tobytes())
    key = digest.hexdigest()
    text = _TEXT.get(key)
    if text is None:
        fields = [f"{_json(k)}:{_json(v)}" for k, v in run.items()]
        fields += [f'"{col}":{numbers(c)}' for col, c in zip(COLUMNS, columns)]
        if len(_TEXT) >= 256:
            _TEXT.pop(next(iter(_TEXT)))
        text = _TEXT[key] = "{" + ",".join(fields) + "}"
    return text


def _json(v: Any) -> str:
    import json

    return json.dumps(v, ensure_ascii=False)


def player(widget_id: str, scenario: str, steps: "pd.DataFrame", names: Mapping[str, str], robot: Any,
           cusps: Sequence[float], max_frames: int = MAX_FRAMES) -> Widget:
    """The player widget of one scenario (see the module docstring)."""
    payload, raw = player_data(steps, names, robot, cusps, max_frames)
    block = data_block(payload, raw)
    shown = html.escape(scenario)
    element = (f'<div class="wb-player" id="{widget_id}" data-scenario="{shown}" role="group" '
               f'aria-label="animated runs on {shown}">{block}</div>')
    text = (f"The HTML page (`report.html`) animates these runs: every controller on `{scenario}` overlaid, "
            "to scale, with play/pause, scrub and speed.")
    return Widget(widget_id, element, ("player.js",), text)
