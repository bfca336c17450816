"""What a sweep spec may ask for, checked before anything is built: its size (at most
:data:`MAX_RUNS` runs, counted from the axis lengths alone), each axis's form, the bounds of
random axes, and the columns its ``[report]`` names; and the values of a grid axis, one at a time.
"""

from __future__ import annotations

import math
from typing import Any, Iterator

from workbench.disturbance import Disturbance
from workbench.errors import Problem, unknown_name
from workbench.metrics import UNITS
from workbench.results import RUN_ID_COLUMNS
from workbench.sweep.spec import MAX_RUNS, Axis, LoadedSpec, axis_problems

__all__ = ["MAX_RUNS", "axis_problems", "axis_size", "axis_values", "column_problems", "count_runs", "fixed_columns",
           "report_problems"]

#: Metric columns every runs.csv of a sweep has, in order.
METRIC_COLUMNS = tuple(UNITS)
SCENARIO_COLUMNS = ("scenario_file", "scenario_sha256", "trajectory", "direction", "ts", "duration", "integrator",
                    "x0", "y0", "theta0", "s_max", "omega_max", "beta_max")


def fixed_columns(axis_columns: list[str]) -> list[str]:
    """The runs.csv columns of a sweep with these axis columns, before ``params`` and the versions."""
    return list(dict.fromkeys([*RUN_ID_COLUMNS, "point", "sample", "wall_time_s", "path", *axis_columns, *METRIC_COLUMNS,
                               *SCENARIO_COLUMNS, *Disturbance().meta()]))


def column_problems(spec: LoadedSpec, source: str) -> list[Problem]:
    """Each axis names its own runs.csv column: two axes with one column, or an axis column that is
    one of the columns every sweep writes (``status``, a metric ...), would lose values silently.
    A scenario column is allowed for the axis that sets that very value (``scenario.simulation.ts``
    labelled ``ts``): the run records the same value there."""
    reserved = set(fixed_columns([])) | {"params"}
    meta = set(SCENARIO_COLUMNS) | set(Disturbance().meta())
    seen: dict[str, int] = {}
    out = []
    for i, axis in enumerate(spec.spec.axes):
        col, key = axis.column, f"axes[{i}].{'label' if axis.label else 'location'}"
        same = col in meta and axis.location.rsplit(".", 1)[-1] == col
        if (col in reserved and not same) or col.startswith("version_"):
            out.append(Problem(source, key, f"column '{col}' is one every sweep writes itself; give the axis another label"))
        elif col in seen:
            out.append(Problem(source, key, f"column '{col}' is also axes[{seen[col]}]'s; give each axis its own label"))
        seen.setdefault(col, i)
    return out


def report_problems(spec: LoadedSpec, source: str) -> list[Problem]:
    """What the ``[report]`` table names must exist, so a finished sweep never fails at its report
    (a line report without an x and without a grid axis draws distributions instead)."""
    rep, axes = spec.spec.report, spec.spec.axes
    columns = fixed_columns([a.column for a in axes])
    out = []
    if rep.x and rep.x not in columns:
        out.append(Problem(source, "report.x", unknown_name("runs.csv column", rep.x, columns)))
    for i, m in enumerate(rep.metrics):
        if m not in METRIC_COLUMNS:
            out.append(Problem(source, f"report.metrics[{i}]", unknown_name("metric", m, METRIC_COLUMNS)))
    for i, g in enumerate(rep.group):
        if g not in columns:
            out.append(Problem(source, f"report.group[{i}]", unknown_name("runs.csv column", g, columns)))
    return out


def count_runs(spec: LoadedSpec, controllers: list[str]) -> tuple[int, str]:
    """Runs a spec asks for at most (before identical runs are merged), computed from the axis
    lengths alone, and the product written out.

    Examples
    --------
    >>> from pathlib import Path
    >>> from workbench.sweep.spec import Axis, SweepSpec
    >>> s = SweepSpec(scenario="s.toml", controllers=["mpc"], samples=2,
    ...               axes=[Axis(location="a", linspace=[0.0, 1.0, 1000.0]), Axis(location="b", values=[1, 2])])
    >>> count_runs(LoadedSpec(s, Path("x.toml"), ""), ["mpc", "fuzzy"])
    (8000, '1000 × 2 grid points × 2 samples × 2 controllers')
    """
    sizes = [axis_size(a) for a in spec.spec.axes if not a.is_random]
    total = math.prod(sizes) * spec.spec.samples * len(controllers)
    grid = " × ".join(str(n) for n in sizes) + " grid points × " if sizes else ""
    return total, (f"{grid}{spec.spec.samples} sample{'s' * (spec.spec.samples != 1)} × {len(controllers)} "
                   f"controller{'s' * (len(controllers) != 1)}")


def axis_size(axis: Axis) -> int:
    if axis.values is not None:
        return len(axis.values)
    return int(axis.linspace[2]) if axis.linspace is not None else 1


def axis_values(axis: Axis) -> Iterator[Any]:
    """The values of a grid axis, one at a time (a linspace is never built as a whole array)."""
    if axis.values is not None:
        yield from axis.values
    elif axis.linspace is not None:
        start, stop, count = axis.linspace
        n = int(count)
        step = (stop - start) / max(1, n - 1)
        for k in range(n):   # numpy.linspace's arithmetic (k·step + start, the end point exact), one at a time
            yield float(stop) if k == n - 1 and n > 1 else float(k * step + start)
