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
======== ============================== ====================================================

MATLAB's ``.fis`` orders a few of these differently (gaussmf [sigma c], sigmf [a c]); the
conversion lives in :mod:`workbench.fuzzy.fis`.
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


def sample(shape: str, params: Sequence[float], universe: np.ndarray) -> np.ndarray:
    """The shape sampled on ``universe`` by scikit-fuzzy itself (membership in [0, 1]).

    Examples
    --------
    >>> sample("trimf", [0.0, 0.5, 1.0], np.linspace(0, 1, 5)).tolist()
    [0.0, 0.5, 1.0, 0.5, 0.0]
    """
    import skfuzzy

    x = np.asarray(universe, dtype=float)
    values = [float(p) for p in params]
    func = getattr(skfuzzy, shape)
    return np.asarray(func(x, values) if SHAPES[shape].packed else func(x, *values), dtype=float)


def universe(lo: float, hi: float, resolution: int) -> np.ndarray:
    """The sampled universe: ``resolution`` equally spaced points from ``lo`` to ``hi``.

    Examples
    --------
    >>> universe(0.0, 1.0, 5).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    return np.linspace(float(lo), float(hi), int(resolution))
