"""The fast engine: a lookup table over each system's input space, with a measured error bound.

For every output system with one or two inputs, the exact evaluator
(:mod:`workbench.fuzzy.inference`, which replicates scikit-fuzzy) is tabulated on a grid that
contains every sample of the input universes, refined ``inference.lookup_refinement`` times (at
least :data:`MIN_REFINEMENT_1D` times for one input). Fewer refinements are used when the table
would exceed :data:`MAX_TABLE_POINTS` points or :data:`MAX_TABLE_WORK` (points × output samples,
which is what building costs); a system whose unrefined table is still too big, or that has
more inputs, is evaluated exactly on every call. Table points where no rule fires hold NaN; a
point whose cell has a NaN corner is evaluated exactly, so "no rule fired" is never
interpolated away.

Two interpolations of the same table exist: :func:`lookup`, plain Python for the one-point hot
path of a control step, and :func:`interpolate`, NumPy for arrays. The error bound compares
:func:`interpolate` with the exact evaluator at 1/4, 1/2 and 3/4 of every cell of a one-input
table, and at the centre and four random points of :data:`BOUND_SAMPLES` cells of a two-input
table, and multiplies the largest difference by :data:`BOUND_FACTOR` = 4/3 (measured when the bound is
first read, :attr:`Table.error_bound`: three of a one-input table's four exact evaluations are
for it, and a table nobody asks the bound of, such as a tuning candidate's, never pays): where the exact
curve is straight on both sides of one kink inside a cell, the interpolation error is a tent
over the cell, and one of 1/4, 1/2, 3/4 sees at least 3/4 of its peak. It is a measurement with
that margin, not a proof (a cell with several kinks, or an unsampled two-input cell, can hide
more; ``docs/rulebases.md``). Tests check both interpolations against SciPy's
``RegularGridInterpolator`` and the bound at fresh points for every inference combination.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.exact import explain_exact
from workbench.fuzzy.inference import System, compile_systems, evaluate, values_and_activations

#: largest table (grid points) built for one system.
MAX_TABLE_POINTS = 250_000
#: largest (table + bound points) × output samples of one table: keeps every build to seconds.
MAX_TABLE_WORK = 30_000_000
#: single-input tables are cheap: they are refined at least this much.
MIN_REFINEMENT_1D = 16
#: cells checked for the error bound of a 2-D table.
BOUND_SAMPLES = 3_000
#: the published bound is the largest measured difference times this (see the module docstring).
BOUND_FACTOR = 4.0 / 3.0


@dataclass
class Table:
    """A tabulated system: grid axes (start, step, size), values (flat, row-major, NaN where no
    rule fired) and the measured error bound [output units], measured when first read
    (:attr:`error_bound`; ``bound`` is None until then) from ``system``, the system tabulated."""

    lo: tuple[float, ...]
    step: tuple[float, ...]
    size: tuple[int, ...]
    values: list[float]
    bound: float | None = None
    system: System | None = field(default=None, repr=False, compare=False)

    @property
    def error_bound(self) -> float:
        """The measured error bound (see the module docstring), measured at the first read."""
        if self.bound is None:
            if self.system is None:
                raise ValueError("the table's error bound was not measured and its system is not known")
            self.bound = measure_bound(self.system, self)
        return self.bound


def bound_points(axes: list[np.ndarray]) -> list[np.ndarray]:
    """The points the error bound of a table on ``axes`` is measured at (see the module docstring)."""
    if len(axes) == 1:
        a = axes[0]
        return [np.concatenate([a[:-1] + f * (a[1:] - a[:-1]) for f in (0.25, 0.5, 0.75)])]
    rng = np.random.default_rng(0)
    k = min(BOUND_SAMPLES, (len(axes[0]) - 1) * (len(axes[1]) - 1))
    out = []
    for a in axes:
        i = rng.integers(0, len(a) - 1, k)
        lo, width = a[i], a[i + 1] - a[i]
        out.append(np.concatenate([lo + 0.5 * width] + [lo + rng.random(k) * width for _ in range(4)]))
    return out


def plan_refinement(system: System, refinement: int) -> int:
    """The refinement a table of ``system`` is built with (0: no table), within the limits."""
    dims = len(system.inputs)
    if dims not in (1, 2):
        return 0
    width = len(system.out_universe) + 2 * len(system.used) if system.kind == "mamdani" else 2
    if dims == 1:
        refinement = max(refinement, MIN_REFINEMENT_1D)

    def cost(r: int) -> tuple[int, int]:
        points = math.prod((len(u) - 1) * r + 1 for u in system.in_universe)
        bound = 3 * (points - 1) if dims == 1 else 5 * BOUND_SAMPLES
        return points, (points + bound) * width

    while refinement >= 1:
        points, work = cost(refinement)
        if points <= MAX_TABLE_POINTS and work <= MAX_TABLE_WORK:
            return refinement
        refinement -= 1
    return 0


def build_table(system: System, refinement: int) -> Table | None:
    """Tabulate ``system`` (one or two inputs, within the limits), or None."""
    r = plan_refinement(system, refinement)
    if r == 0:
        return None
    axes = [np.linspace(u[0], u[-1], (len(u) - 1) * r + 1) for u in system.in_universe]
    mesh = np.meshgrid(*axes, indexing="ij")
    values = values_and_activations(system, [m.ravel() for m in mesh])[0]
    return Table(tuple(float(a[0]) for a in axes), tuple(float(a[1] - a[0]) for a in axes),
                 tuple(len(a) for a in axes), values.tolist(), None, system)


def measure_bound(system: System, table: Table) -> float:
    """The error bound of ``table`` (a table of ``system``): the largest difference between
    :func:`interpolate` and the exact evaluator at the bound points, times :data:`BOUND_FACTOR`."""
    axes = [np.linspace(u[0], u[-1], n) for u, n in zip(system.in_universe, table.size)]
    points = bound_points(axes)
    exact = values_and_activations(system, points)[0]
    approx = interpolate(table, points)
    ok = np.isfinite(exact) & np.isfinite(approx)
    return BOUND_FACTOR * float(np.max(np.abs(exact[ok] - approx[ok]), initial=0.0))


def interpolate(table: Table, x: Sequence[np.ndarray]) -> np.ndarray:
    """Linear (1-D) or bilinear (2-D) interpolation of ``table`` at arrays of points inside the
    universes; NaN where a corner is NaN."""
    vals = np.asarray(table.values)
    pos = [(np.asarray(xi, dtype=float) - lo) / st for xi, lo, st in zip(x, table.lo, table.step)]
    idx = [np.clip(p.astype(int), 0, n - 2) for p, n in zip(pos, table.size)]
    frac = [p - i for p, i in zip(pos, idx)]
    if len(table.size) == 1:
        a, b = vals[idx[0]], vals[idx[0] + 1]
        return np.asarray(a + frac[0] * (b - a))
    n1 = table.size[1]
    k = idx[0] * n1 + idx[1]
    f, g = frac
    return np.asarray((vals[k] * (1 - g) + vals[k + 1] * g) * (1 - f) + (vals[k + n1] * (1 - g) + vals[k + n1 + 1] * g) * f)


def lookup(table: Table, x: Sequence[float]) -> float:
    """Interpolate ``table`` at one point ``x`` (already inside the universes); NaN if a corner is NaN."""
    vals = table.values
    if len(table.size) == 1:
        n = table.size[0]
        pos = (x[0] - table.lo[0]) / table.step[0]
        i = min(max(int(pos), 0), n - 2)
        f = pos - i
        a, b = vals[i], vals[i + 1]
        return a + f * (b - a)
    n0, n1 = table.size
    p = (x[0] - table.lo[0]) / table.step[0]
    q = (x[1] - table.lo[1]) / table.step[1]
    i = min(max(int(p), 0), n0 - 2)
    j = min(max(int(q), 0), n1 - 2)
    f, g = p - i, q - j
    k = i * n1 + j
    a, b, c, d = vals[k], vals[k + 1], vals[k + n1], vals[k + n1 + 1]
    return (a * (1 - g) + b * g) * (1 - f) + (c * (1 - g) + d * g) * f


class FastEngine:
    """Lookup tables (1–2 inputs) or exact inference: scikit-fuzzy's result within the table bound."""

    name = "fast"

    def __init__(self, rb: RuleBase, tables: bool | list[Table | None] = True):
        self.rulebase = rb
        self.systems = compile_systems(rb)
        if isinstance(tables, list):
            self.tables = tables
        else:
            self.tables = [build_table(s, rb.inference.lookup_refinement) if tables else None for s in self.systems]
        self._plan = [(s.output, s.inputs, s.bounds, s, t) for s, t in zip(self.systems, self.tables)]
        self._line: list[tuple[str, str, float, float, float, int, list[float], System]] = []
        for s, t in zip(self.systems, self.tables):
            if t is not None and len(t.size) == 1:   # the hot path of single-input systems, inlined below
                self._line.append((s.output, s.inputs[0], s.bounds[0][0], s.bounds[0][1], 1.0 / t.step[0],
                                   t.size[0] - 2, t.values, s))
        self._all_lines = len(self._line) == len(self._plan)

    @property
    def error_bounds(self) -> dict[str, float]:
        """Measured table error per output [output units] (0 for exactly evaluated outputs); reading
        it measures the bounds not yet measured."""
        return {s.output: (t.error_bound if t else 0.0) for s, t in zip(self.systems, self.tables)}

    def _point(self, values: Mapping[str, float]) -> dict[str, float]:
        if self._all_lines:
            out = {}
            for output, name, lo, hi, inv, last, vals, system in self._line:
                x = values[name]
                x = lo if x < lo else (hi if x > hi else x)
                pos = (x - lo) * inv
                i = int(pos)
                if i > last:
                    i = last
                a = vals[i]
                y = a + (pos - i) * (vals[i + 1] - a)
                out[output] = y if y == y else evaluate(system, [x])[0]
            return out
        out = {}
        for output, inputs, bounds, system, table in self._plan:
            xs = [min(max(float(values[n]), lo), hi) for n, (lo, hi) in zip(inputs, bounds)]
            y = lookup(table, xs) if table is not None else math.nan
            if y != y:  # NaN: no table, or a corner where no rule fired → exact
                y = evaluate(system, xs)[0]
            out[output] = y
        return out

    def evaluate(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Crisp outputs for ``values`` (input name → number or array); NaN where no rule fired."""
        if all(isinstance(values[n], (int, float)) for n in self.rulebase.inputs if n in values):
            return self._point(values)
        shape = np.broadcast_shapes(*(np.shape(values[n]) for n in self.rulebase.inputs))
        out = {}
        for output, inputs, bounds, system, table in self._plan:
            xs = [np.clip(np.broadcast_to(np.asarray(values[n], dtype=float), shape).ravel(), lo, hi)
                  for n, (lo, hi) in zip(inputs, bounds)]
            y = interpolate(table, xs) if table is not None else np.full(math.prod(shape), np.nan)
            bad = np.isnan(y)
            if bad.any():
                y[bad] = values_and_activations(system, [x[bad] for x in xs])[0]
            out[output] = y.reshape(shape)
        return out

    def explain(self, values: Mapping[str, Any]) -> dict[str, tuple[Any, dict[str, Any]]]:
        """Per output: exact crisp values (NaN if no rule fired) and each rule's activation."""
        return explain_exact(self.systems, values)
