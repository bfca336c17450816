"""Fuzzy operators as name → function registries: t-norms (AND), s-norms (OR), implications and
aggregations, each a NumPy ufunc-like function of two arrays.

The names are the ones a rule file uses (``[inference] and = "product"``); MATLAB's ``.fis``
names map onto them in :mod:`~workbench.fuzzy.fis`. Every function takes membership degrees in
[0, 1] (aggregation ``sum`` may exceed 1, as scikit-fuzzy's does) and works element-wise, so the
same registry serves the exact engine, the fast engine's tables and scikit-fuzzy's ``and_func`` /
``or_func`` / ``accumulation_method`` hooks.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

Op = Callable[[Any, Any], Any]


def probabilistic_sum(a: Any, b: Any) -> Any:
    """a + b − a·b (the probabilistic OR, MATLAB's ``probor``).

    Examples
    --------
    >>> float(probabilistic_sum(np.float64(0.5), np.float64(0.5)))
    0.75
    """
    return a + b - a * b


def bounded_sum(a: Any, b: Any) -> Any:
    """min(1, a + b) (Łukasiewicz OR).

    Examples
    --------
    >>> float(bounded_sum(np.float64(0.5), np.float64(0.75)))
    1.0
    """
    return np.minimum(1.0, a + b)


def bounded_difference(a: Any, b: Any) -> Any:
    """max(0, a + b − 1) (Łukasiewicz AND, the bounded difference).

    Examples
    --------
    >>> float(bounded_difference(np.float64(0.5), np.float64(0.75))), float(bounded_difference(np.float64(0.2), np.float64(0.3)))
    (0.25, 0.0)
    """
    return np.maximum(0.0, a + b - 1.0)


def plain_sum(a: Any, b: Any) -> Any:
    """a + b, not clipped: how scikit-fuzzy accumulates with ``sum``.

    Examples
    --------
    >>> float(plain_sum(np.float64(0.5), np.float64(0.75)))
    1.25
    """
    return a + b


#: AND of the if clauses (t-norms).
AND_OPS: dict[str, Op] = {"min": np.fmin, "product": np.multiply, "bounded_difference": bounded_difference}
#: OR of the if clauses (s-norms).
OR_OPS: dict[str, Op] = {"max": np.fmax, "probabilistic_sum": probabilistic_sum, "bounded_sum": bounded_sum}
#: how the activations of one output term accumulate over the rules, in rule order.
AGGREGATIONS: dict[str, Op] = {"max": np.fmax, "sum": plain_sum, "probabilistic_sum": probabilistic_sum}
#: how an activation shapes its consequent set: clip (min) or scale (product).
IMPLICATIONS: dict[str, Op] = {"min": np.minimum, "product": np.multiply}
#: Mamdani defuzzifiers and Sugeno output methods, by system type.
MAMDANI_DEFUZZIFIERS = ("centroid", "bisector", "mom", "som", "lom")
SUGENO_METHODS = ("wtaver", "wtsum")
