"""Axis locations: what ``axes[i].location`` names, and how a value is applied.

Three families (a registry of prefixes, no substring matching):

- ``scenario.<path>`` — any key of the scenario file, with ``[i]`` for list items:
  ``scenario.simulation.ts``, ``scenario.initial.pose[2]``, ``scenario.trajectory.direction``,
  ``scenario.trajectory`` (a whole table, e.g. ``{name = "figure8"}``),
  ``scenario.disturbance.pose_noise[0]`` (the ``[disturbance]`` table exists with its defaults);
- ``start.distance`` [m], ``start.bearing`` [rad], ``start.heading`` [rad] — the start pose in
  polar coordinates about the reference start point; the heading is relative to the reference
  heading at t = 0. Components not swept keep the base scenario's values;
- ``controllers.<name>.<option>`` — a controller option (``controllers.kanayama.kx``,
  ``controllers.mpc.horizon``, ``controllers.mpc.q``); ``controllers.fuzzy.rulebase.<path>`` —
  any value of the rule base by its location (``...rulebase.inputs.range_error.terms.Z.params[2]``),
  and ``controllers.fuzzy.rulebase.<inputs|outputs>.<variable>.scale`` — a factor on that
  variable's universe and every term parameter.
"""

from __future__ import annotations

import copy
import math
import re
from typing import Any

from workbench.errors import did_you_mean

_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_\-]*)((?:\[\d+\])*)$")

#: Derived start-pose locations.
START = ("start.distance", "start.bearing", "start.heading")


def parse_path(text: str) -> list[str | int]:
    """Split a dotted location into keys and list indices.

    Examples
    --------
    >>> parse_path("initial.pose[2]")
    ['initial', 'pose', 2]
    >>> parse_path("a..b")
    Traceback (most recent call last):
    ...
    ValueError: 'a..b' is not a dotted key path (like simulation.ts or initial.pose[0])
    """
    out: list[str | int] = []
    for part in text.split("."):
        m = _PART.match(part)
        if not m:
            raise ValueError(f"'{text}' is not a dotted key path (like simulation.ts or initial.pose[0])")
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return out


def check_path(data: Any, path: list[str | int], prefix: str) -> str | None:
    """``None`` if ``path`` exists in ``data``, else a message naming the first missing part.

    Examples
    --------
    >>> check_path({"simulation": {"ts": 0.1}}, ["simulation", "tss"], "scenario")
    "unknown location 'scenario.simulation.tss' (did you mean 'ts'?); valid keys of scenario.simulation: ts"
    """
    node, here = data, prefix
    for part in path:
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                size = len(node) if isinstance(node, list) else 0
                return f"unknown location: {here} has no item [{part}] (it has {size})"
            node, here = node[part], f"{here}[{part}]"
        else:
            if not isinstance(node, dict) or part not in node:
                keys = sorted(node) if isinstance(node, dict) else []
                return (f"unknown location '{prefix}.{'.'.join(str(p) for p in path)}'{did_you_mean(part, keys)}; "
                        f"valid keys of {here}: {', '.join(keys) or '(none: not a table)'}")
            node, here = node[part], f"{here}.{part}"
    return None


def set_path(data: Any, path: list[str | int], value: Any) -> Any:
    """A copy of ``data`` with ``value`` at ``path`` (the input is not changed).

    Examples
    --------
    >>> d = {"initial": {"pose": [1.0, 2.0, 0.0]}}
    >>> set_path(d, ["initial", "pose", 2], 0.5), d["initial"]["pose"][2]
    ({'initial': {'pose': [1.0, 2.0, 0.5]}}, 0.0)
    """
    out = copy.deepcopy(data)
    node = out
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = copy.deepcopy(value)
    return out


def scale_variable(variable: dict[str, Any], factor: float) -> dict[str, Any]:
    """A rule-base variable with its universe and every term parameter multiplied by ``factor``.

    Examples
    --------
    >>> scale_variable({"universe": [0.0, 1.0], "terms": {"Z": {"shape": "trimf", "params": [0, 0, 0.5]}}}, 2.0)
    {'universe': [0.0, 2.0], 'terms': {'Z': {'shape': 'trimf', 'params': [0.0, 0.0, 1.0]}}}
    """
    out = copy.deepcopy(variable)
    out["universe"] = [float(u) * factor for u in out["universe"]]
    for term in out["terms"].values():
        term["params"] = [float(p) * factor for p in term["params"]]
    return out


def place_start(pose: list[float], ref_start: tuple[float, float, float], distance: float | None,
                bearing: float | None, heading: float | None) -> list[float]:
    """Start pose from polar coordinates about the reference start (x_r0, y_r0, θ_r0).

    ``distance`` [m] and ``bearing`` [rad] place the position; ``heading`` [rad] is the robot
    heading minus θ_r0. ``None`` keeps that component of ``pose``.

    Examples
    --------
    >>> [round(v, 6) for v in place_start([1.1, 0.8, 0.0], (1.1, 1.6, 0.0), 2.0, None, None)]
    [1.1, -0.4, 0.0]
    """
    x0, y0, th0 = ref_start
    d0 = math.hypot(pose[0] - x0, pose[1] - y0)
    b0 = math.atan2(pose[1] - y0, pose[0] - x0)
    d = d0 if distance is None else distance
    b = b0 if bearing is None else bearing
    th = pose[2] if heading is None else th0 + heading
    return [x0 + d * math.cos(b), y0 + d * math.sin(b), th]
