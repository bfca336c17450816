"""Sugeno (Takagi–Sugeno–Kang) outputs: each rule concludes a crisp value, constant or linear in
the inputs, and the output is their weighted average or weighted sum.

With wᵢ the activation of rule i (its firing, from the clauses folded as for Mamdani, times its
weight) and zᵢ its consequent — ``constant`` [z] or ``linear`` [p1 … pn, c] giving
z = p1·x1 + … + pn·xn + c over the system's inputs in file order (MATLAB's convention; the
inputs clipped to their universes, as everywhere) —

- ``wtaver``: y = Σ wᵢ zᵢ / Σ wᵢ  (zero- and first-order Sugeno, MATLAB's default),
- ``wtsum``:  y = Σ wᵢ zᵢ.

No rule fired (Σ wᵢ = 0) gives NaN. ``implication`` and ``aggregation`` do not apply. Inputs are
fuzzified with each term's formula at the input value, as MATLAB does (a Sugeno system samples
nothing), where Mamdani systems interpolate the sampled terms as scikit-fuzzy does.
scikit-fuzzy has no Sugeno systems: the exact and fast engines evaluate them.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from workbench.fuzzy.compiled import System


def consequents(system: System, xs: Sequence[np.ndarray]) -> np.ndarray:
    """Every output term's crisp value at every point, (terms, points): coefficients · (x, 1)."""
    coef = system.out_mf
    z = np.broadcast_to(coef[:, -1:], (coef.shape[0], xs[0].size if xs else 1)).copy()
    for k, x in enumerate(xs):
        z += coef[:, k:k + 1] * x[None, :]
    return z


def sugeno_values(system: System, acts: np.ndarray, xs: Sequence[np.ndarray]) -> np.ndarray:
    """Crisp Sugeno outputs, (points,), from the rule activations (rules, points) and the clipped inputs."""
    z = consequents(system, xs)[[r.term for r in system.rules]]          # (rules, points)
    num = (acts * z).sum(axis=0)
    den = acts.sum(axis=0)
    fired = np.any(acts > 0, axis=0)
    if system.defuzzification == "wtsum":
        return np.where(fired, num, np.nan)
    return np.where(fired, num / np.where(fired, den, 1.0), np.nan)
