"""A rule base compiled for inference: one :class:`System` per output, sampled arrays only.

Built by :func:`workbench.fuzzy.inference.compile_systems` once per engine; read by the exact
(Mamdani and Sugeno), fast and checking code. No scikit-fuzzy objects, nothing mutable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.fuzzy.operators import Op


@dataclass(frozen=True)
class CompiledRule:
    """One rule as it acts on one output: clauses (input position, term row, hedges), the join,
    the output term row and the weight."""

    index: int
    label: str
    clauses: tuple[tuple[int, int, tuple[str, ...]], ...]
    join: str
    term: int
    weight: float


@dataclass(frozen=True)
class System:
    """The single-output system of one output (sampled arrays, no scikit-fuzzy objects)."""

    output: str
    kind: str                              # "mamdani" or "sugeno"
    inputs: tuple[str, ...]
    in_universe: tuple[np.ndarray, ...]
    in_mf: tuple[np.ndarray, ...]          # per input: (terms, samples)
    in_terms: tuple[tuple[str, ...], ...]
    out_universe: np.ndarray               # Mamdani: the sampled output universe
    out_mf: np.ndarray                     # Mamdani: (terms, samples); Sugeno: (terms, inputs + 1) coefficients
    out_terms: tuple[str, ...]
    used: tuple[int, ...]                  # output term rows some rule names, in term order
    rules: tuple[CompiledRule, ...]
    and_op: Op
    or_op: Op
    accumulate: Op
    implication: str
    defuzzification: str
    in_shapes: tuple[tuple[tuple[str, tuple[float, ...]], ...], ...] = ()   # per input: (shape, params) of each term

    @property
    def bounds(self) -> tuple[tuple[float, float], ...]:
        """(min, max) of every input universe."""
        return tuple((float(u[0]), float(u[-1])) for u in self.in_universe)
