"""The fast engine's lookup tables evaluated at B points at once
(:class:`workbench.fuzzy.fast.FastEngine`), the same arithmetic as its one-point path.

Inputs are clipped to their universes; a one-input table is interpolated linearly, a two-input
table bilinearly, with the index and fraction computed exactly as the one-point code computes
them (when every system has a one-input table the engine's inlined path multiplies by the
inverse step, otherwise :func:`workbench.fuzzy.fast.lookup` divides by the step; both are
mirrored). A point whose cell has a corner where no rule fired (NaN), or a system without a
table, is evaluated exactly (:func:`workbench.fuzzy.inference.values_and_activations`) at those
points only, as the single run does, so "no rule fired" is never interpolated away.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from workbench.fuzzy.fast import Table
from workbench.fuzzy.inference import System, values_and_activations


def _line(table: Table, vals: np.ndarray, x: np.ndarray, inverse: bool) -> np.ndarray:
    pos = (x - table.lo[0]) * (1.0 / table.step[0]) if inverse else (x - table.lo[0]) / table.step[0]
    i = np.minimum(pos.astype(np.int64), table.size[0] - 2) if inverse else \
        np.clip(pos.astype(np.int64), 0, table.size[0] - 2)
    a = vals[i]
    return np.asarray(a + (pos - i) * (vals[i + 1] - a))


def _plane(table: Table, vals: np.ndarray, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    (n0, n1), (lo0, lo1), (st0, st1) = table.size, table.lo, table.step
    p, q = (x0 - lo0) / st0, (x1 - lo1) / st1
    i, j = np.clip(p.astype(np.int64), 0, n0 - 2), np.clip(q.astype(np.int64), 0, n1 - 2)
    f, g = p - i, q - j
    k = i * n1 + j
    a, b, c, d = vals[k], vals[k + 1], vals[k + n1], vals[k + n1 + 1]
    return np.asarray((a * (1 - g) + b * g) * (1 - f) + (c * (1 - g) + d * g) * f)


class TableEvaluator:
    """``evaluate(values)`` of a fast engine for arrays (B,) of inputs, equal to its one-point path."""

    def __init__(self, engine: Any):
        self.plan: list[tuple[System, Table | None, np.ndarray]] = [
            (s, t, np.asarray(t.values if t is not None else [], dtype=float))
            for s, t in zip(engine.systems, engine.tables)]
        self.inverse = all(t is not None and len(t.size) == 1 for _, t, _ in self.plan)

    def evaluate(self, values: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Crisp outputs at every point; NaN where no rule fired."""
        out = {}
        for system, table, vals in self.plan:
            xs = [np.minimum(np.maximum(np.asarray(values[n], dtype=float), lo), hi)
                  for n, (lo, hi) in zip(system.inputs, system.bounds)]
            if table is None:
                y = np.full(len(xs[0]) if xs else 1, np.nan)
            elif len(table.size) == 1:
                y = _line(table, vals, xs[0], self.inverse)
            else:
                y = _plane(table, vals, xs[0], xs[1])
            bad = np.isnan(y)
            if bad.any():
                y = y.copy()
                y[bad] = values_and_activations(system, [x[bad] for x in xs])[0]
            out[system.output] = y
        return out
