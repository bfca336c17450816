"""Membership shapes: one registry, one parameter convention.

Every shape takes its parameters in scikit-fuzzy's positional order (``skfuzzy.<shape>(x, *params)``),
all positions and widths in the units of the variable's universe:

======== ============================== ====================================================
shape    params                         meaning
======== ============================== ====================================================
trimf    [a, b, c]                      feet a, c and peak b, a <= b <= c
trapmf   [a, b, c, d]                   feet a, d and shoulders b, c, a <= b <= c <= d
gaussmf  [mean, sigma]                  centre and standard deviation (sigma > 0)
gauss2mf [mean1, sigma1, mean2, sigma2] left and right Gaussian flanks, plateau between means
gbellmf  [a, b, c]                      half width a > 0, slope b > 0, centre c
sigmf    [b, c]                         centre b and slope c (c > 0 rises, c < 0 falls)
smf      [a, b]                         S-curve rising from a (0) to b (1), a < b
zmf      [a, b]                         Z-curve falling from a (1) to b (0), a < b
pimf     [a, b, c, d]                   S from a to b, plateau b..c, Z from c to d
dsigmf   [b1, c1, b2, c2]               sigmf(b1, c1) − sigmf(b2, c2) (centres b, slopes c)
psigmf   [b1, c1, b2, c2]               sigmf(b1, c1) · sigmf(b2, c2)
======== ============================== ====================================================

These are all eleven shapes of scikit-fuzzy 0.5.0's ``skfuzzy.membership``. MATLAB's ``.fis``
orders a few of them differently (gaussmf [sigma c], gauss2mf [sigma1 c1 sigma2 c2], sigmf
[a c], dsigmf and psigmf [a1 c1 a2 c2]); the conversion lives in :mod:`workbench.fuzzy.fis`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np


def _ordered(p: Sequence[float]) -> str:
    return "" if all(p[i] <= p[i + 1] for i in range(len(p) - 1)) else "must be in non-decreasing order"


def _positive(*index: int) -> Callable[[Sequence[float]], str]:
    def check(p: Sequence[float]) -> str:
        bad = [i for i in index if not p[i] > 0]
        return f"parameter {bad[0] + 1} must be > 0" if bad else ""
    return check


def _gauss2(p: Sequence[float]) -> str:
    return _positive(1, 3)(p) or ("" if p[0] <= p[2] else "mean1 must be <= mean2")


def _strict(p: Sequence[float]) -> str:
    return "" if p[0] < p[1] else "must satisfy a < b"


def _sig(p: Sequence[float]) -> str:
    return "" if p[1] != 0 else "slope c must not be 0"


def _sig2(p: Sequence[float]) -> str:
    return "" if p[1] != 0 and p[3] != 0 else "slopes c1 and c2 must not be 0"


@dataclass(frozen=True)
class Shape:
    """A membership shape: parameter names and the rule their values must satisfy."""

    name: str
    params: tuple[str, ...]
    check: Callable[[Sequence[float]], str]
    packed: bool = False  # scikit-fuzzy takes the parameters as one list (trimf, trapmf)


#: shape name → :class:`Shape` (the function is ``skfuzzy.<name>``).
SHAPES: dict[str, Shape] = {s.name: s for s in (
    Shape("trimf", ("a", "b", "c"), _ordered, packed=True),
    Shape("trapmf", ("a", "b", "c", "d"), _ordered, packed=True),
    Shape("gaussmf", ("mean", "sigma"), _positive(1)),
    Shape("gauss2mf", ("mean1", "sigma1", "mean2", "sigma2"), _gauss2),
    Shape("gbellmf", ("a", "b", "c"), _positive(0, 1)),
    Shape("sigmf", ("b", "c"), _sig),
    Shape("smf", ("a", "b"), _strict),
    Shape("zmf", ("a", "b"), _strict),
    Shape("pimf", ("a", "b", "c", "d"), _ordered),
    Shape("dsigmf", ("b1", "c1", "b2", "c2"), _sig2),
    Shape("psigmf", ("b1", "c1", "b2", "c2"), _sig2),
)}


def param_problem(shape: str, params: Sequence[float]) -> str:
    """Why ``params`` do not fit ``shape`` ("" when they do).

    Examples
    --------
    >>> param_problem("trimf", [0, 1, 2]), param_problem("trimf", [0, 1])
    ('', 'trimf takes 3 parameters [a, b, c], got 2')
    >>> param_problem("trimf", [2, 1, 0])
    'trimf parameters [a, b, c] must be in non-decreasing order, got [2, 1, 0]'
    """
    s = SHAPES[shape]
    names = ", ".join(s.params)
    if len(params) != len(s.params):
        return f"{shape} takes {len(s.params)} parameters [{names}], got {len(params)}"
    msg = s.check(params)
    return f"{shape} parameters [{names}] {msg}, got {list(params)}" if msg else ""


def _trimf(x: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    y = np.zeros(len(x))
    if a != b:
        idx = (a < x) & (x < b)
        y[idx] = (x[idx] - a) / float(b - a)
    if b != c:
        idx = (b < x) & (x < c)
        y[idx] = (c - x[idx]) / float(c - b)
    y[x == b] = 1
    return y


def _trapmf(x: np.ndarray, a: float, b: float, c: float, d: float) -> np.ndarray:
    y = np.ones(len(x))
    idx = x <= b
    y[idx] = _trimf(x[idx], a, b, b)
    idx = x >= c
    y[idx] = _trimf(x[idx], c, c, d)
    y[(x < a) | (x > d)] = 0.0
    return y


def _gaussmf(x: np.ndarray, mean: float, sigma: float) -> np.ndarray:
    return np.asarray(np.exp(-((x - mean) ** 2.0) / (2 * sigma ** 2.0)))


def _gauss2mf(x: np.ndarray, m1: float, s1: float, m2: float, s2: float) -> np.ndarray:
    y = np.ones(len(x))
    i1, i2 = x <= m1, x > m2
    y[i1] = _gaussmf(x[i1], m1, s1)
    y[i2] = _gaussmf(x[i2], m2, s2)
    return y


def _gbellmf(x: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    return np.asarray(1.0 / (1.0 + np.abs((x - c) / a) ** (2 * b)))


def _sigmf(x: np.ndarray, b: float, c: float) -> np.ndarray:
    return np.asarray(1.0 / (1.0 + np.exp(-c * (x - b))))


def _rise(y: np.ndarray, x: np.ndarray, a: float, b: float, lower: np.ndarray, upper: np.ndarray) -> None:
    """The S-curve from a (0) to b (1) on the points ``lower`` (first half) and ``upper`` (second)."""
    y[lower] = 2.0 * ((x[lower] - a) / (b - a)) ** 2.0
    y[upper] = 1 - 2.0 * ((x[upper] - b) / (b - a)) ** 2.0


def _fall(y: np.ndarray, x: np.ndarray, a: float, b: float, upper: np.ndarray, lower: np.ndarray) -> None:
    """The Z-curve from a (1) to b (0) on the points ``upper`` (first half) and ``lower`` (second)."""
    y[upper] = 1 - 2.0 * ((x[upper] - a) / (b - a)) ** 2.0
    y[lower] = 2.0 * ((x[lower] - b) / (b - a)) ** 2.0


def _smf(x: np.ndarray, a: float, b: float) -> np.ndarray:
    y = np.ones(len(x))
    y[x <= a] = 0
    _rise(y, x, a, b, (a <= x) & (x <= (a + b) / 2.0), ((a + b) / 2.0 <= x) & (x <= b))
    return y


def _zmf(x: np.ndarray, a: float, b: float) -> np.ndarray:
    y = np.ones(len(x))
    _fall(y, x, a, b, (a <= x) & (x < (a + b) / 2.0), ((a + b) / 2.0 <= x) & (x <= b))
    y[x >= b] = 0
    return y


def _pimf(x: np.ndarray, a: float, b: float, c: float, d: float) -> np.ndarray:
    y = np.ones(len(x))
    y[x <= a] = 0
    _rise(y, x, a, b, (a <= x) & (x <= (a + b) / 2.0), ((a + b) / 2.0 < x) & (x <= b))
    _fall(y, x, c, d, (c <= x) & (x < (c + d) / 2.0), ((c + d) / 2.0 <= x) & (x <= d))
    y[x >= d] = 0
    return y


def _dsigmf(x: np.ndarray, b1: float, c1: float, b2: float, c2: float) -> np.ndarray:
    return _sigmf(x, b1, c1) - _sigmf(x, b2, c2)


def _psigmf(x: np.ndarray, b1: float, c1: float, b2: float, c2: float) -> np.ndarray:
    return _sigmf(x, b1, c1) * _sigmf(x, b2, c2)


#: shape name → NumPy function of (x, *params): scikit-fuzzy 0.5.0's formulas written again, so
#: sampling a rule base needs no scikit-fuzzy import (tests hold them equal to the library's).
FUNCTIONS: dict[str, Callable[..., np.ndarray]] = {
    "trimf": _trimf, "trapmf": _trapmf, "gaussmf": _gaussmf, "gauss2mf": _gauss2mf, "gbellmf": _gbellmf,
    "sigmf": _sigmf, "smf": _smf, "zmf": _zmf, "pimf": _pimf, "dsigmf": _dsigmf, "psigmf": _psigmf,
}


def sample(shape: str, params: Sequence[float], universe: np.ndarray) -> np.ndarray:
    """The shape sampled on ``universe`` (membership in [0, 1]; NaN where the parameters divide by zero).

    Examples
    --------
    >>> sample("trimf", [0.0, 0.5, 1.0], np.linspace(0, 1, 5)).tolist()
    [0.0, 0.5, 1.0, 0.5, 0.0]
    """
    x = np.asarray(universe, dtype=float)
    with np.errstate(all="ignore"):
        return np.asarray(FUNCTIONS[shape](x, *[np.float64(p) for p in params]), dtype=float)   # numpy scalars: overflow is inf, not OverflowError


def library_sample(shape: str, params: Sequence[float], universe: np.ndarray) -> np.ndarray:
    """The shape sampled by scikit-fuzzy itself (the reference :func:`sample` is tested against)."""
    import skfuzzy

    x = np.asarray(universe, dtype=float)
    values = [float(p) for p in params]
    func = getattr(skfuzzy, shape)
    with np.errstate(all="ignore"):
        return np.asarray(func(x, values) if SHAPES[shape].packed else func(x, *values), dtype=float)


def universe(lo: float, hi: float, resolution: int) -> np.ndarray:
    """The sampled universe: ``resolution`` equally spaced points from ``lo`` to ``hi``.

    Examples
    --------
    >>> universe(0.0, 1.0, 5).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    return np.linspace(float(lo), float(hi), int(resolution))
