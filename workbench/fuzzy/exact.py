"""The exact engine: :mod:`~workbench.fuzzy.inference` on every call, scalars or arrays in.

Inputs are given by name as numbers or NumPy arrays (broadcast together); each output comes
back as a float for scalar inputs and as an array of the broadcast shape otherwise, NaN where
no rule of that output fired. :meth:`ExactEngine.explain` adds every rule's activation (firing
× weight) per output.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.inference import System, compile_systems, values_and_activations


def _scalar(values: Mapping[str, Any], names: Sequence[str]) -> bool:
    return all(np.ndim(values[n]) == 0 for n in names)


def explain_exact(systems: Sequence[System], values: Mapping[str, Any]) -> dict[str, tuple[Any, dict[str, Any]]]:
    """Per output of ``systems``: crisp values and each rule's activation (label → value), at the
    points ``values`` (input name → number or array). Mamdani systems take the general path of
    :mod:`~workbench.fuzzy.defuzzify` (scikit-fuzzy's upsampled grid, point by point), so the exact
    engine gives scikit-fuzzy's numbers bit for bit; the fast path (exact to ~1e-15 relative, not
    to the bit) builds lookup tables."""
    names = sorted({n for s in systems for n in s.inputs})
    scalar = _scalar(values, names)
    shape = np.broadcast_shapes(*(np.shape(values[n]) for n in names)) if names else ()
    out: dict[str, tuple[Any, dict[str, Any]]] = {}
    points = int(np.prod(shape))
    for s in systems:
        xs = [np.broadcast_to(np.asarray(values[n], dtype=float), shape).ravel() for n in s.inputs]
        y, acts = values_and_activations(s, xs or [np.zeros(max(1, points))], general=True)
        y = np.broadcast_to(y, (points,))   # an output no rule names reads no input: one NaN for all points
        if scalar:
            out[s.output] = (float(y[0]), {r.label: float(a[0]) for r, a in zip(s.rules, acts)})
        else:
            out[s.output] = (y.reshape(shape), {r.label: a.reshape(shape) for r, a in zip(s.rules, acts)})
    return out


class ExactEngine:
    """Exact inference on every call (scikit-fuzzy's arithmetic for Mamdani; Sugeno as MATLAB)."""

    name = "exact"

    def __init__(self, rb: RuleBase):
        self.rulebase = rb
        self.systems = compile_systems(rb)
        self.error_bounds = {s.output: 0.0 for s in self.systems}

    def explain(self, values: Mapping[str, Any]) -> dict[str, tuple[Any, dict[str, Any]]]:
        """Per output: crisp values (NaN where no rule fired) and each rule's activation."""
        return explain_exact(self.systems, values)

    def evaluate(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Crisp outputs for ``values`` (input name → number or array); NaN where no rule fired."""
        return {o: y for o, (y, _) in self.explain(values).items()}
