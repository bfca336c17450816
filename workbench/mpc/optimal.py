"""The same finite-horizon problem solved numerically by ``control.optimal`` (independent check).

Used by the tests (equality with the closed form) and by ``workbench bench`` (its cost per step).
The time-varying error model is a discrete ``control.nlsys`` with state
x = (e, e_r, τ): e(k+1) = A(τ) e + B(τ) u, e_r(k+1) = A_r e_r (so e_r(k+i) = A_r^i e(k)) and
τ(k+1) = τ + 1 indexing A(k+τ). python-control sums the integral cost over i = 0 … h−1 and adds
the terminal cost at i = h, which with L = (e_r − e)ᵀQ(e_r − e) + uᵀRu and terminal
(e_r − e)ᵀQ(e_r − e) is exactly Σ_{i=1..h} (e_r − e)ᵀQ(e_r − e) + Σ_{i=0..h−1} uᵀRu.
"""

from __future__ import annotations

from typing import Any

import control
import control.optimal as opt
import numpy as np

from workbench.errors import SimulationError


def optimal_problem(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, a_r: np.ndarray,
                    ts: float) -> tuple[Any, Any, Any, np.ndarray]:
    """(system, integral cost, terminal cost, time points) of the horizon problem."""
    h = a.shape[0]

    def update(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        i = min(int(round(x[6])), h - 1)
        return np.concatenate((a[i] @ x[:3] + b[i] @ u, a_r @ x[3:6], [x[6] + 1.0]))

    sys = control.nlsys(update, None, inputs=2, states=7, outputs=7, dt=ts, name="error_model")

    def stage(x: np.ndarray, u: np.ndarray) -> float:
        d = x[3:6] - x[:3]
        return float(d @ q @ d + u @ r @ u)

    def terminal(x: np.ndarray, u: np.ndarray) -> float:
        d = x[3:6] - x[:3]
        return float(d @ q @ d)

    return sys, stage, terminal, np.arange(h + 1) * ts


def solve_optimal(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, a_r: np.ndarray, e: np.ndarray,
                  ts: float, ftol: float = 1e-14) -> np.ndarray:
    """U* (h, 2) minimising the horizon cost from e(k), by ``control.optimal.solve_ocp`` (SLSQP);
    :class:`~workbench.errors.SimulationError` if the optimiser reports no success (its inputs are
    then not a solution and must not stand in for one)."""
    sys, stage, terminal, timepts = optimal_problem(a, b, q, r, a_r, ts)
    x0 = np.concatenate((e, e, [0.0]))
    res = opt.solve_ocp(sys, timepts, x0, stage, terminal_cost=terminal, initial_guess=np.zeros((2, len(timepts))),
                        minimize_method="SLSQP", minimize_options={"ftol": ftol, "maxiter": 2000}, print_summary=False)
    if not res.success:
        raise SimulationError(f"control.optimal.solve_ocp did not solve the horizon problem: {res.message}")
    return np.asarray(res.inputs, dtype=float)[:, :-1].T
