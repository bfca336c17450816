"""Mamdani aggregation and defuzzification on arrays of points, as scikit-fuzzy 0.5.0 computes them.

For each point the output universe is upsampled with the points where every used output term
crosses its cut (``skfuzzy``'s ``_interp_universe_fast``: ``>`` for a zero cut, ``>=`` otherwise),
each term is clipped (``min``) or scaled (``product``) by its cut and the terms are combined with
max. The upsampled grids of many points are stacked into one (points, G) array: every point's grid
is its universe plus two crossing candidates per term, sorted, with unused candidates set to the
first universe point. A repeated point is marked, so every defuzzifier sees each point once, as
``np.union1d`` gives it to scikit-fuzzy. Points where some term crosses its cut more than twice
(a term that is not unimodal on the samples) are recomputed one by one with ``np.union1d``.

For ``centroid``, ``mom``, ``som`` and ``lom`` (:data:`DEFUZZIFIERS`) the grid is not built: the
aggregated set on the universe samples is one (points × samples) max of the shaped terms, the
samples' trapezoid area and moment are linear in its values (two matrix–vector products), and the
segments that contain cut crossings are corrected exactly (:class:`Crossings`); crossings of
unimodal terms are found by binary search. ``bisector`` and points with a term crossing more than
twice take the general path (:data:`GENERAL`, the grid built as rows), which the fast path is tested
against, with scikit-fuzzy itself. A point's value does not depend on the other points evaluated
with it, bit for bit (the batched simulation relies on it).

The defuzzifiers replicate ``skfuzzy.defuzzify``: ``centroid`` and ``bisector`` treat the set as
straight lines between the points; ``bisector`` keeps the library's quirk that a zero segment
just before the halving segment counts as no area before it; ``mom``, ``som``, ``lom`` take the
mean, smallest and largest point where the set is at its maximum.
"""

from __future__ import annotations

from typing import Callable

import numpy as np


#: (points × universe samples) values the fast path computes at once: small enough for the CPU's cache.
BLOCK_VALUES = 65536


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


def _scanned(row: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(first, last, has, many) transitions of ``row >= y`` (``row > 0`` where y = 0) per level, by a scan."""
    n = len(row)
    above = row[None, :] >= y[:, None]
    zero = np.nonzero(y == 0.0)[0]
    if zero.size:
        above[zero] = row > 0.0
    d = above[:, 1:] != above[:, :-1]
    return d.argmax(axis=1), n - 2 - d[:, ::-1].argmax(axis=1), d.any(axis=1), np.count_nonzero(d, axis=1) > 2


def _bisected(row: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, None] | None:
    """:func:`_scanned` for a unimodal ``row`` (rising to its first maximum, then falling) by
    binary search of both sides, whose ``above`` is one interval [a, b]; None if not unimodal."""
    n, p = len(row), int(np.argmax(row))
    rise, fall = row[:p + 1], row[p:][::-1]
    if np.any(np.diff(rise) < 0) or np.any(np.diff(fall) < 0):
        return None
    side = np.where(y == 0.0, 1, 0)                        # '>' for a zero level, '>=' otherwise
    a = np.where(side == 1, np.searchsorted(rise, y, "right"), np.searchsorted(rise, y, "left"))
    b = p + len(fall) - 1 - np.where(side == 1, np.searchsorted(fall, y, "right"), np.searchsorted(fall, y, "left"))
    inside, left, right = a <= p, a > 0, b < n - 1
    has = inside & (left | right)
    first, last = np.where(left, a - 1, b), np.where(right, b, a - 1)
    return np.clip(first, 0, n - 2), np.clip(last, 0, n - 2), has, None


def first_last_crossings(x: np.ndarray, mf: np.ndarray, c: np.ndarray, search: bool = False, feet: bool = True
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z, valid, many): each term's first and last crossing of its cut at every point, (points,
    2 · terms) (``_interp_universe_fast``'s points when a term crosses at most twice; one crossing is
    given twice), which of them exist, and which points have a term crossing more than twice.
    ``search``: find the crossings of unimodal terms by binary search instead of a scan;
    ``feet=False``: only where the cut is above 0."""
    points = c.shape[0]
    z = np.zeros((points, 2 * mf.shape[0]))
    valid = np.zeros((points, 2 * mf.shape[0]), dtype=bool)
    many = np.zeros(points, dtype=bool)
    for t in range(mf.shape[0]):
        rows = slice(None) if feet else np.nonzero(c[:, t] > 0.0)[0]
        row, y = mf[t], c[rows, t]
        found = _bisected(row, y) if search else None
        first, last, has, more = found if found is not None else _scanned(row, y)
        if more is not None:
            many[rows] |= more
        for k, i in enumerate((first, last)):
            den = row[i + 1] - row[i]
            z[rows, 2 * t + k] = x[i] + (y - row[i]) * (x[i + 1] - x[i]) / np.where(den != 0.0, den, 1.0)
            valid[rows, 2 * t + k] = has
    return z, valid, many


def upsampled(x: np.ndarray, mf: np.ndarray, c: np.ndarray, implication: str
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(grid, set, first, many): the stacked upsampled grids (points, G), the aggregated set on
    them, which grid points are first occurrences, and which points need the one-by-one path."""
    points, n = c.shape[0], len(x)
    z, valid, many = first_last_crossings(x, mf, c)
    grid = np.sort(np.concatenate([np.broadcast_to(x, (points, n)), np.where(valid, z, x[0])], axis=1), axis=1)
    first = np.ones_like(grid, dtype=bool)
    first[:, 1:] = grid[:, 1:] != grid[:, :-1]
    return grid, aggregate_sets(x, mf, c, grid, implication), first, many


class Crossings:
    """The aggregated set of many points as scikit-fuzzy's upsampled grid holds it, without building
    that grid. On the universe samples it is one (points × samples) max of the shaped terms
    (``on_x``, made block by block and kept only with ``keep``), reduced at once to the trapezoid
    area and moment of the samples' segments (``area_x``, ``moment_x``: matrix–vector products,
    both linear in the values) and to its values at each crossing's segment ends (``y_lo``,
    ``y_hi``). The cut crossings ``z`` (points, K), sorted per point and ``valid`` first, carry the
    set's value ``at_z`` and the segment ``seg`` they lie in. Every crossing splits its segment;
    several in one segment, one on a sample and repeated ones are pieces of zero width
    (``np.union1d`` keeps each point once; the pieces add nothing). ``feet=False`` leaves out the
    crossings of zero cuts, which are samples (to an ulp), so pieces of no width."""

    def __init__(self, x: np.ndarray, mf: np.ndarray, c: np.ndarray, implication: str, feet: bool = True,
                 keep: bool = False):
        points, n = c.shape[0], len(x)
        product = implication == "product"
        z, valid, self.many = first_last_crossings(x, mf, c, search=True, feet=feet)
        order = np.argsort(np.where(valid, z, np.inf), axis=1, kind="stable")
        order = order[:, :max(1, int(np.count_nonzero(valid, axis=1).max(initial=0)))]   # the crossings only
        z, valid = np.take_along_axis(z, order, axis=1), np.take_along_axis(valid, order, axis=1)
        z = np.where(valid, z, x[0])
        seg = np.clip(np.searchsorted(x, z.ravel(), side="right") - 1, 0, n - 2).reshape(z.shape)
        slopes = np.diff(mf, axis=1) / np.diff(x)[None, :]
        # the set at the crossings from the terms whose cut is above 0 there (the others shape to
        # <= 0, which the max with 0 ignores), at most ``fired`` per point, one slot at a time
        fired = max(1, int(np.count_nonzero(c > 0.0, axis=1).max(initial=0)))
        terms = np.argsort(c <= 0.0, axis=1, kind="stable")[:, :fired]
        dz, last = z - x[seg], np.nonzero(z == x[-1])
        self.at_z = np.zeros(z.shape)
        for f in range(fired):                        # (points, K) arrays only: memory stays small
            term = terms[:, f:f + 1]
            at = term * (n - 1) + seg
            up = slopes.take(at) * dz + mf.take(at + term)                   # np.interp's arithmetic
            up[last] = mf[term[last[0], 0], -1]                               # and its last sample exactly
            cut = np.take_along_axis(c, term, axis=1)
            np.maximum(self.at_z, cut * up if product else np.minimum(cut, up), out=self.at_z)
        dx = np.diff(x)
        w_area, w_moment = np.zeros(n), np.zeros(n)                   # the samples' weights in the area, moment
        w_area[:-1] += 0.5 * dx
        w_area[1:] += 0.5 * dx
        w_moment[:-1] += 0.5 * dx * (x[:-1] + dx / 3.0)
        w_moment[1:] += 0.5 * dx * (x[:-1] + 2.0 * dx / 3.0)
        supports = [(t, slice(int(sup[0]), int(sup[-1]) + 1)) for t, sup in
                    ((t, np.nonzero(row > 0.0)[0]) for t, row in enumerate(mf)) if sup.size]
        sums, self.y_lo, self.y_hi = np.empty((points, 2)), np.empty(z.shape), np.empty(z.shape)
        self.positive = np.empty(points, dtype=bool)
        self.on_x = np.empty((points, n)) if keep else None
        step = max(1, BLOCK_VALUES // n)
        block = np.empty((step, n))
        for s in range(0, points, step):              # blocks of rows that stay in the CPU cache
            e = min(points, s + step)
            b = block[:e - s]
            b.fill(0.0)
            for t, cols in supports:                  # each term where its cut is above 0 and it is
                on = np.nonzero(c[s:e, t] > 0.0)[0]   # (the rest shapes to <= 0)
                if on.size:
                    row, ct = mf[t, cols], c[s + on, t:t + 1]
                    b[on, cols] = np.maximum(b[on, cols], ct * row if product else np.minimum(ct, row))
            # the matrix-vector products by einsum, one row at a time: a point's sums do not depend
            # on the other points of the block (a BLAS product's rounding may)
            sums[s:e, 0], sums[s:e, 1] = np.einsum("ij,j->i", b, w_area), np.einsum("ij,j->i", b, w_moment)
            rows = np.arange(e - s)[:, None]
            self.y_lo[s:e], self.y_hi[s:e] = b[rows, seg[s:e]], b[rows, seg[s:e] + 1]
            self.positive[s:e] = np.any(b > 0.0, axis=1)
            if self.on_x is not None:
                self.on_x[s:e] = b
        self.area_x, self.moment_x = sums[:, 0], sums[:, 1]
        self.x, self.z, self.seg, self.valid = x, z, seg, valid

    def empty(self) -> np.ndarray:
        """Points whose aggregated set is 0 everywhere on the grid."""
        return ~(self.positive | np.any(self.valid & (self.at_z > 0), axis=1))

    def pieces(self) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...], np.ndarray, np.ndarray]:
        """(left, right, valid, end): the trapezoids (x1, x2, y1, y2) that turn the universe's
        segments into the upsampled grid's: per crossing the piece from the previous grid point to
        it (where ``valid``), and after the last crossing of a segment (``end``) the piece to the
        segment's end, which replaces the whole segment."""
        x, z, g, seg, v = self.x, self.z, self.at_z, self.seg, self.valid
        prev = np.zeros_like(v)
        prev[:, 1:] = v[:, :-1] & v[:, 1:] & (seg[:, :-1] == seg[:, 1:])
        end = v.copy()
        end[:, :-1] &= ~prev[:, 1:]
        x_lo = x[seg]
        left_x, left_y = x_lo.copy(), self.y_lo.copy()
        left_x[:, 1:] = np.where(prev[:, 1:], z[:, :-1], x_lo[:, 1:])
        left_y[:, 1:] = np.where(prev[:, 1:], g[:, :-1], self.y_lo[:, 1:])
        return (left_x, z, left_y, g), (z, x[seg + 1], g, self.y_hi), v, end


def _in_order(a: np.ndarray) -> np.ndarray:
    """Sum of each row from left to right: the zeros that pad a point's crossings to the widest
    point's count add nothing exactly, so a point's sum does not depend on the other points."""
    total = a[:, 0].copy()
    for k in range(1, a.shape[1]):
        total += a[:, k]
    return total


def _trapezoids(x1: np.ndarray, x2: np.ndarray, y1: np.ndarray, y2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Area and first moment (area × centroid) of the trapezoids under straight lines (y1 → y2)."""
    dx, s = x2 - x1, y1 + y2
    return 0.5 * dx * s, 0.5 * dx * (x1 * s + dx * (2.0 * y2 + y1) / 3.0)


def _centroid_fast(x: np.ndarray, mf: np.ndarray, c: np.ndarray, implication: str) -> tuple[np.ndarray, ...]:
    """(value, empty, many): ``skfuzzy.defuzz(…, 'centroid')`` of every point: the samples'
    trapezoids (two matrix–vector products) corrected by the pieces the crossings cut."""
    sets = Crossings(x, mf, c, implication, feet=False)
    left, right, valid, end = sets.pieces()
    area_l, moment_l = _trapezoids(*left)
    area_r, moment_r = _trapezoids(*right)
    area_s, moment_s = _trapezoids(x[sets.seg], right[1], sets.y_lo, sets.y_hi)
    area = sets.area_x + _in_order(np.where(valid, area_l, 0.0) + np.where(end, area_r - area_s, 0.0))
    moment = sets.moment_x + _in_order(np.where(valid, moment_l, 0.0) + np.where(end, moment_r - moment_s, 0.0))
    return moment / np.maximum(area, np.finfo(float).eps), sets.empty(), sets.many


_Fast = Callable[[np.ndarray, np.ndarray, np.ndarray, str], tuple[np.ndarray, ...]]


def _of_maximum_fast(pick: str) -> _Fast:
    def method(x: np.ndarray, mf: np.ndarray, c: np.ndarray, implication: str) -> tuple[np.ndarray, ...]:
        sets = Crossings(x, mf, c, implication, keep=True)
        return _of_maximum_sets(sets, pick), sets.empty(), sets.many
    return method


def _of_maximum_sets(sets: Crossings, pick: str) -> np.ndarray:
    """mom, som or lom on the upsampled grid: the samples and the crossings where the set is at
    its maximum (each grid point once for the mean)."""
    z, g, on_x = sets.z, np.where(sets.valid, sets.at_z, -np.inf), np.asarray(sets.on_x)
    top = np.maximum(on_x.max(axis=1), g.max(axis=1))[:, None]
    at_x, at_z = on_x == top, g == top
    if pick == "som":
        return np.minimum(np.where(at_x, sets.x, np.inf).min(axis=1), np.where(at_z, z, np.inf).min(axis=1))
    if pick == "lom":
        return np.maximum(np.where(at_x, sets.x, -np.inf).max(axis=1), np.where(at_z, z, -np.inf).max(axis=1))
    new = np.ones_like(at_z)                              # each grid point once: not a sample, not repeated
    new[:, 1:] = z[:, 1:] != z[:, :-1]
    new &= (z != sets.x[sets.seg]) & (z != sets.x[sets.seg + 1])
    at_z &= new
    count = np.count_nonzero(at_x, axis=1) + np.count_nonzero(at_z, axis=1)
    return (_row_sum(np.where(at_x, sets.x, 0.0)) + _in_order(np.where(at_z, z, 0.0))) / count


#: the defuzzifiers with a fast path on the universe samples (the others build the upsampled grid).
_ON_SAMPLES: dict[str, _Fast] = {
    "centroid": _centroid_fast, "mom": _of_maximum_fast("mom"), "som": _of_maximum_fast("som"),
    "lom": _of_maximum_fast("lom")}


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


def _defuzzifier(name: str, fast: bool) -> Callable[[np.ndarray, np.ndarray, np.ndarray, str], np.ndarray]:
    on_grid = _ON_GRID[name]
    on_samples = _ON_SAMPLES.get(name) if fast else None

    def defuzzify(x: np.ndarray, mf: np.ndarray, c: np.ndarray, implication: str) -> np.ndarray:
        if on_samples is not None:
            value, empty, many = on_samples(x, mf, c, implication)
        else:
            grid, agg, first, many = upsampled(x, mf, c, implication)
            value, empty = on_grid(grid, agg, first), ~np.any(agg > 0, axis=1)
        value[empty] = np.nan
        for k in np.nonzero(many)[0]:
            g = np.union1d(x, crossings(x, mf, c[k]))[None, :]
            one = aggregate_sets(x, mf, c[k:k + 1], g, implication)
            value[k] = on_grid(g, one, np.ones_like(g, dtype=bool))[0] if np.any(one > 0) else np.nan
        return value
    defuzzify.__name__ = name
    defuzzify.__doc__ = f"Crisp values by {name} of the aggregated sets at every point (NaN where empty)."
    return defuzzify


#: defuzzifier registry: name → function (universe, term samples, cuts (points, terms), implication);
#: the fast path on the universe samples where the defuzzifier has one (``bisector`` has not).
DEFUZZIFIERS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray, str], np.ndarray]] = {
    name: _defuzzifier(name, fast=True) for name in _ON_GRID}
#: the same defuzzifiers on the upsampled grid built as rows (points, G), sorted per point: the
#: general path, which the fast path is tested and benchmarked against.
GENERAL: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray, str], np.ndarray]] = {
    name: _defuzzifier(name, fast=False) for name in _ON_GRID}
