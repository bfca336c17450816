"""The fast engine: a lookup table over each system's input space, with a measured error bound.

For every output system with one or two inputs, the exact evaluator
(:mod:`workbench.fuzzy.inference`, which replicates scikit-fuzzy) is tabulated on a grid that
contains every sample of the input universes, refined ``inference.lookup_refinement`` times
(at least :data:`MIN_REFINEMENT_1D` times for one input; fewer when the grid would exceed
:data:`MAX_TABLE_POINTS`). A step interpolates the table
(linear or bilinear) in plain Python. Table points where no rule fires hold NaN; a cell with a
NaN corner is evaluated exactly, so "no rule fired" is never interpolated away. The worst-case
interpolation error is measured at build time on the cell centres (all of them in 1-D; in 2-D
a deterministic sample of cells, at the centre and at one random point inside each) and
reported as ``error_bound``. Systems with more inputs are
evaluated exactly on every call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.inference import System, compile_systems, evaluate, evaluate_many

#: largest table (grid points) built for one system.
MAX_TABLE_POINTS = 250_000
#: single-input tables are cheap: they are refined at least this much.
MIN_REFINEMENT_1D = 16
#: cells checked for the error bound of a 2-D table.
BOUND_SAMPLES = 3_000


@dataclass
class Table:
    """A tabulated system: grid axes, values (flat, row-major, NaN where no rule fired) and bound."""

    lo: tuple[float, ...]
    step: tuple[float, ...]
    size: tuple[int, ...]
    values: list[float]
    error_bound: float


def build_table(system: System, refinement: int) -> Table | None:
    """Tabulate ``system`` (one or two inputs), or None when it has more inputs."""
    dims = len(system.inputs)
    if dims not in (1, 2):
        return None
    n0 = len(system.in_universe[0])
    if dims == 1:
        refinement = max(refinement, MIN_REFINEMENT_1D)
    while refinement > 1 and ((n0 - 1) * refinement + 1) ** dims > MAX_TABLE_POINTS:
        refinement -= 1
    axes = [np.linspace(u[0], u[-1], (len(u) - 1) * refinement + 1) for u in system.in_universe]
    if math.prod(len(a) for a in axes) > MAX_TABLE_POINTS:
        return None
    mesh = np.meshgrid(*axes, indexing="ij")
    values = evaluate_many(system, [m.ravel() for m in mesh]).tolist()
    table = Table(tuple(float(a[0]) for a in axes), tuple(float(a[1] - a[0]) for a in axes),
                  tuple(len(a) for a in axes), values, 0.0)
    table.error_bound = _bound(system, table, axes)
    return table


def _bound(system: System, table: Table, axes: list[np.ndarray]) -> float:
    """Max |table − exact| at cell centres (all of them in 1-D; in 2-D a fixed sample of cells, at
    their centres and at one random point inside each)."""
    if len(axes) == 1:
        points = [((axes[0][:-1] + axes[0][1:]) / 2.0)]
    else:
        rng = np.random.default_rng(0)
        k = min(BOUND_SAMPLES, (len(axes[0]) - 1) * (len(axes[1]) - 1))
        i = rng.integers(0, len(axes[0]) - 1, k)
        j = rng.integers(0, len(axes[1]) - 1, k)
        u, v = rng.random(k), rng.random(k)   # centres of k cells and k points anywhere in cells
        points = [np.concatenate([(axes[0][i] + axes[0][i + 1]) / 2.0, axes[0][i] + u * (axes[0][i + 1] - axes[0][i])]),
                  np.concatenate([(axes[1][j] + axes[1][j + 1]) / 2.0, axes[1][j] + v * (axes[1][j + 1] - axes[1][j])])]
    exact = evaluate_many(system, points)
    worst = 0.0
    for k in range(points[0].size):
        approx = lookup(table, [float(p[k]) for p in points])
        if math.isfinite(exact[k]) and math.isfinite(approx):
            worst = max(worst, abs(float(exact[k]) - approx))
    return worst


def lookup(table: Table, x: Sequence[float]) -> float:
    """Interpolate ``table`` at ``x`` (already inside the universes); NaN if a corner is NaN."""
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
    """The default engine: lookup tables (1–2 inputs) or exact NumPy inference, same result as scikit-fuzzy."""

    name = "fast"

    def __init__(self, rb: RuleBase, tables: bool = True):
        self.rulebase = rb
        self.systems = compile_systems(rb)
        self.tables = [build_table(s, rb.inference.lookup_refinement) if tables else None for s in self.systems]
        self._plan = []
        self._line: list[tuple[str, str, float, float, float, int, list[float], System]] = []
        for s, t in zip(self.systems, self.tables):
            self._plan.append((s.output, s.inputs, s.bounds, s, t))
            if t is not None and len(t.size) == 1:   # the hot path of single-input systems, inlined below
                self._line.append((s.output, s.inputs[0], s.bounds[0][0], s.bounds[0][1], 1.0 / t.step[0],
                                   t.size[0] - 2, t.values, s))
        self._all_lines = len(self._line) == len(self._plan)

    @property
    def error_bounds(self) -> dict[str, float]:
        """Measured table error per output [output units] (0 for exactly evaluated outputs)."""
        return {s.output: (t.error_bound if t else 0.0) for s, t in zip(self.systems, self.tables)}

    def evaluate(self, values: Mapping[str, float]) -> dict[str, float]:
        """Crisp outputs for ``values`` (input name → value); NaN where no rule fired."""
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

    def explain(self, values: Mapping[str, float]) -> dict[str, tuple[float, dict[str, float]]]:
        """Per output: exact crisp value (NaN if no rule fired) and each rule's activation."""
        out = {}
        for output, inputs, bounds, system, _ in self._plan:
            x = [min(max(float(values[n]), lo), hi) for n, (lo, hi) in zip(inputs, bounds)]
            y, acts = evaluate(system, x)
            out[output] = (y, {r.label: float(a) for r, a in zip(system.rules, acts)})
        return out
