"""Mamdani aggregation and defuzzification on arrays of points, as scikit-fuzzy 0.5.0 computes them.

For each point the output universe is upsampled with the points where every used output term
crosses its cut (``skfuzzy``'s ``_interp_universe_fast``: ``>`` for a zero cut, ``>=`` otherwise),
each term is clipped (``min``) or scaled (``product``) by its cut and the terms are combined with
max. The upsampled grids of many points are stacked into one (points, G) array: every point's grid
is its universe plus two crossing candidates per term, sorted, with unused candidates set to the
first universe point. A repeated point is marked, so every defuzzifier sees each point once, as
``np.union1d`` gives it to scikit-fuzzy. Points where some term crosses its cut more than twice
(a term that is not unimodal on the samples) are recomputed one by one with ``np.union1d``.

The defuzzifiers replicate ``skfuzzy.defuzzify``: ``centroid`` and ``bisector`` treat the set as
straight lines between the points; ``bisector`` keeps the library's quirk that a zero segment
just before the halving segment counts as no area before it; ``mom``, ``som``, ``lom`` take the
mean, smallest and largest point where the set is at its maximum.
"""

from __future__ import annotations

from typing import Callable

import numpy as np


def crossings(x: np.ndarray, mf: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Universe points where each sampled term ``mf[k]`` crosses its level ``y[k]``, all terms at once.

    Examples
    --------
    >>> crossings(np.array([0.0, 1.0, 2.0]), np.array([[0.0, 1.0, 0.0]]), np.array([0.5])).tolist()
    [0.5, 1.5]
    """
    above = np.where(y[:, None] == 0.0, mf > 0.0, mf >= y[:, None])
    rows, idx = np.nonzero(np.diff(above, axis=1))
    m0, m1 = mf[rows, idx], mf[rows, idx + 1]
    return x[idx] + (y[rows] - m0) * (x[idx + 1] - x[idx]) / (m1 - m0)


def aggregate_sets(x: np.ndarray, mf: np.ndarray, c: np.ndarray, grid: np.ndarray, implication: str) -> np.ndarray:
    """The aggregated set on ``grid`` (points, G): max over terms of each term, interpolated from
    its samples ``mf`` (terms, n) with ``np.interp``'s own arithmetic (slope · (x − x_j) + f_j, the
    last sample exactly), so ties at a maximum are the ones scikit-fuzzy sees, and clipped /
    scaled by its cut ``c`` (points, terms). A term adds nothing where its cut is 0, so it is
    interpolated only at the points where it is not."""
    n = len(x)
    j = np.clip(np.searchsorted(x, grid.ravel(), side="right") - 1, 0, n - 2).reshape(grid.shape)
    dxg = grid - x[j]
    last = grid == x[-1]
    slopes = np.diff(mf, axis=1) / np.diff(x)[None, :]
    agg = np.zeros_like(grid)
    for t in range(mf.shape[0]):
        rows = np.nonzero(c[:, t] > 0)[0]
        if rows.size == 0:
            continue
        jj = j[rows]
        up = np.where(last[rows], mf[t, -1], slopes[t].take(jj) * dxg[rows] + mf[t].take(jj))
        cut = c[rows, t:t + 1]
        agg[rows] = np.maximum(agg[rows], cut * up if implication == "product" else np.minimum(cut, up))
    return agg


def upsampled(x: np.ndarray, mf: np.ndarray, c: np.ndarray, implication: str
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(grid, set, first, many): the stacked upsampled grids (points, G), the aggregated set on
    them, which grid points are first occurrences, and which points need the one-by-one path."""
    points, n = c.shape[0], len(x)
    cand = [np.broadcast_to(x, (points, n))]
    many = np.zeros(points, dtype=bool)
    for t in range(mf.shape[0]):
        row, y = mf[t], c[:, t:t + 1]
        above = np.where(y == 0.0, row[None, :] > 0.0, row[None, :] >= y)
        d = np.diff(above, axis=1)
        many |= d.sum(axis=1) > 2
        has = d.any(axis=1)
        for i in (d.argmax(axis=1), n - 2 - d[:, ::-1].argmax(axis=1)):
            den = row[i + 1] - row[i]
            xc = x[i] + (c[:, t] - row[i]) * (x[i + 1] - x[i]) / np.where(den != 0.0, den, 1.0)
            cand.append(np.where(has, xc, x[0])[:, None])
    grid = np.sort(np.concatenate(cand, axis=1), axis=1)
    first = np.ones_like(grid, dtype=bool)
    first[:, 1:] = grid[:, 1:] != grid[:, :-1]
    return grid, aggregate_sets(x, mf, c, grid, implication), first, many


def _row_sum(a: np.ndarray) -> np.ndarray:
    """Sum of each row, in the same order whatever the number of rows: the rows are made
    contiguous first (a strided reduction adds in another order than a single row's pairwise
    sum), so a point's crisp value does not depend on which other points it is evaluated with."""
    return np.ascontiguousarray(a).sum(axis=1)


def _centroid(grid: np.ndarray, agg: np.ndarray, first: np.ndarray) -> np.ndarray:
    dx = np.diff(grid, axis=1)
    y1, y2 = agg[:, :-1], agg[:, 1:]
    s = y1 + y2
    area = 0.5 * dx * s
    ok = (s > 0) & (dx > 0)
    moment = np.where(ok, grid[:, :-1] + dx * (2.0 * y2 + y1) / (3.0 * np.where(ok, s, 1.0)), 0.0)
    return _row_sum(moment * area) / np.maximum(_row_sum(area), np.finfo(float).eps)


def _bisector(grid: np.ndarray, agg: np.ndarray, first: np.ndarray) -> np.ndarray:
    dx = np.diff(grid, axis=1)
    y1, y2 = agg[:, :-1], agg[:, 1:]
    real = dx > 0                                          # not a repeated point
    counted = real & ~((y1 == 0.0) & (y2 == 0.0))
    area = np.where(counted, 0.5 * dx * (y1 + y2), 0.0)
    running = np.add.accumulate(area, axis=1)
    accum = np.where(counted, running, 0.0)
    total = running[:, -1]
    index = np.argmax(accum >= (total / 2.0)[:, None], axis=1)
    rows = np.arange(grid.shape[0])
    seg = np.arange(dx.shape[1])[None, :]
    last_real = np.maximum.accumulate(np.where(real, seg, -1), axis=1)
    prev = np.where(index > 0, last_real[rows, np.maximum(index - 1, 0)], -1)
    sub = np.where(prev >= 0, accum[rows, np.maximum(prev, 0)], 0.0)
    x1, x2 = grid[rows, index], grid[rows, index + 1]
    a, b = agg[rows, index], agg[rows, index + 1]
    sub = total / 2.0 - sub
    w = x2 - x1
    with np.errstate(divide="ignore", invalid="ignore"):
        m = (b - a) / w
        u = np.where(a == b, sub / a + x1,
                     np.where(a == 0.0, x1 + np.sqrt(2.0 * sub * w / b),
                              np.where(b == 0.0, x2 - np.sqrt(w * w - (2.0 * sub * w / a)),
                                       x1 - (a - np.sqrt(a * a + 2.0 * m * sub)) / m)))
    return u


def _of_maximum(pick: str) -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    def method(grid: np.ndarray, agg: np.ndarray, first: np.ndarray) -> np.ndarray:
        at = (agg == agg.max(axis=1, keepdims=True)) & first
        if pick == "mom":
            return _row_sum(grid * at) / at.sum(axis=1)
        if pick == "som":
            return np.where(at, grid, np.inf).min(axis=1)
        return np.where(at, grid, -np.inf).max(axis=1)
    return method


_ON_GRID: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]] = {
    "centroid": _centroid, "bisector": _bisector, "mom": _of_maximum("mom"), "som": _of_maximum("som"),
    "lom": _of_maximum("lom"),
}


def _defuzzifier(name: str) -> Callable[[np.ndarray, np.ndarray, np.ndarray, str], np.ndarray]:
    on_grid = _ON_GRID[name]

    def defuzzify(x: np.ndarray, mf: np.ndarray, c: np.ndarray, implication: str) -> np.ndarray:
        grid, agg, first, many = upsampled(x, mf, c, implication)
        value = on_grid(grid, agg, first)
        value[~np.any(agg > 0, axis=1)] = np.nan
        for k in np.nonzero(many)[0]:
            g = np.union1d(x, crossings(x, mf, c[k]))[None, :]
            one = aggregate_sets(x, mf, c[k:k + 1], g, implication)
            value[k] = on_grid(g, one, np.ones_like(g, dtype=bool))[0] if np.any(one > 0) else np.nan
        return value
    defuzzify.__name__ = name
    defuzzify.__doc__ = f"Crisp values by {name} of the aggregated sets at every point (NaN where empty)."
    return defuzzify


#: defuzzifier registry: name → function (universe, term samples, cuts (points, terms), implication).
DEFUZZIFIERS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray, str], np.ndarray]] = {
    name: _defuzzifier(name) for name in _ON_GRID}
