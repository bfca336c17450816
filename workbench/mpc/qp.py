"""The QP of the constrained Klančar–Škrjanc MPC (not in the paper): constraints, when it has a
solution, and OSQP behind one small class whose every failure is reported, never hidden.

Decision vector U = (u1, u2) over the horizon, with the command v_j = v_ff,j − u1_j,
ω_j = ω_ff,j − u2_j and the wheel-centre speeds s_R,L = v ± a·ω, a = D/2 (Eq. 5). For every
j = 0 … h−1, with every bound tightened by the margin m (``qp.margin``) so the solver's tolerance
never shows as a violation of the robot's real limits:

- |v_j| ≤ V = S_max − m and |ω_j| ≤ W = Ω_max − m (what Eq. 9 would otherwise enforce afterwards);
- |s_R,j − s_R,j−1| ≤ d = β_max·Ts − m and the same for s_L (Eq. 10), s_{−1} being the previous
  wheel speeds p = (p_R, p_L).

When the QP has a solution (derivation in ``docs/mpc.md``): in u = s_R + s_L = 2v and
w = s_R − s_L = 2aω the speed box is the rectangle |u| ≤ 2V, |w| ≤ 2aW and the wheel-change
square around p is the diamond |u − u_p| + |w − w_p| ≤ 2d, so the first move exists exactly when
the L1 distance from p to the rectangle is at most 2d:

    max(0, |v_p| − V) + a·max(0, |ω_p| − W) ≤ d,

and the later moves exist then too (each may repeat the one before). The controller's own
commands always satisfy |v| ≤ S_max and |ω| ≤ Ω_max, so every QP of a run is feasible when

    V > 0, W > 0, m·(2 + a) ≤ β_max·Ts       (the margin condition)

and the run's initial wheel speeds satisfy the condition above. :func:`feasibility_problems`
checks both when the controller is built (a located error, never a run that silently does
nothing), and that m is at least OSQP's own tolerance on a constraint,
eps_abs + eps_rel·max(S_max, Ω_max, β_max·Ts), so a solved QP also keeps the real limits.

:class:`BoxQP` is set up once (fixed sparsity pattern) and updated and warm-started every step.
It checks the data before OSQP sees it (finite, lower bounds below upper ones: OSQP would print
a validation error to the terminal, keep the previous problem and report its old status), runs
with OSQP's printing off, and returns OSQP's status; the controller treats anything but a
solution inside the limits as a failure of the run, located at its step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sparse

from workbench.errors import Problem
from workbench.mpc.settings import QPSettings
from workbench.robot import RobotParams

#: OSQP statuses accepted as a solution (the solution is also checked against the robot's limits).
ACCEPTED = (int(osqp.SolverStatus.OSQP_SOLVED), int(osqp.SolverStatus.OSQP_SOLVED_INACCURATE))


def dense_upper_csc(n: int) -> tuple[sparse.csc_matrix, np.ndarray, np.ndarray]:
    """An n×n upper-triangular CSC pattern (all entries stored) and its (row, col) order.

    Examples
    --------
    >>> m, rows, cols = dense_upper_csc(2)
    >>> rows.tolist(), cols.tolist(), m.nnz
    ([0, 0, 1], [0, 1, 1], 3)
    """
    cols, rows = np.tril_indices(n)
    indptr = np.concatenate(([0], np.cumsum(np.arange(1, n + 1))))
    return sparse.csc_matrix((np.ones(len(rows)), rows, indptr), shape=(n, n)), rows, cols


def constraint_matrix(h: int, axle_length: float) -> sparse.csc_matrix:
    """Rows: u1_j (h), u2_j (h), wheel-change right (h), wheel-change left (h).

    Examples
    --------
    >>> constraint_matrix(2, 0.2).toarray()[4:6].tolist()
    [[1.0, 0.1, 0.0, 0.0], [-1.0, -0.1, 1.0, 0.1]]
    """
    n = 2 * h
    a = np.zeros((4 * h, n))
    half = 0.5 * axle_length
    for j in range(h):
        a[j, 2 * j] = 1.0
        a[h + j, 2 * j + 1] = 1.0
        for side, sign in ((2, 1.0), (3, -1.0)):
            a[side * h + j, 2 * j] = 1.0
            a[side * h + j, 2 * j + 1] = sign * half
            if j:
                a[side * h + j, 2 * j - 2] = -1.0
                a[side * h + j, 2 * j - 1] = -sign * half
    return sparse.csc_matrix(a)


def first_move_slack(wheels: tuple[float, float], robot: RobotParams, ts: float, margin: float) -> float:
    """d − [max(0, |v_p| − V) + a·max(0, |ω_p| − W)] [m/s]: ≥ 0 exactly when a first move from the
    wheel speeds ``wheels`` = (s_R, s_L) [m/s] exists (module docstring).

    Examples
    --------
    >>> rb = RobotParams()                     # S_max 0.5 m/s, Ω_max 13 rad/s, β_max 3 m/s², D = 1/13 m
    >>> round(first_move_slack((0.0, 0.0), rb, 0.1, 1e-4), 6)        # at rest: d = 0.3 − 1e-4
    0.2999
    >>> first_move_slack((30.0, 30.0), rb, 0.1, 1e-4) < 0           # 30 m/s: v is 29.5 m/s too fast
    True
    """
    a = 0.5 * robot.axle_length
    v, w = 0.5 * (wheels[0] + wheels[1]), (wheels[0] - wheels[1]) / robot.axle_length
    excess = max(0.0, abs(v) - (robot.s_max - margin)) + a * max(0.0, abs(w) - (robot.omega_max - margin))
    return robot.max_wheel_acceleration * ts - margin - excess


def feasibility_problems(qs: QPSettings, robot: RobotParams, ts: float, start: tuple[float, float],
                         source: str, start_key: str) -> list[Problem]:
    """Why some QP of a run with these settings could have no solution (module docstring), each
    located in ``source``; ``start_key`` names where the initial wheel speeds ``start`` come from."""
    m, a, d = qs.margin, 0.5 * robot.axle_length, robot.max_wheel_acceleration * ts
    out = []
    if m >= robot.s_max or m >= robot.omega_max:
        out.append(Problem(source, "mpc.qp.margin", f"must be below S_max = {robot.s_max:.6g} m/s and Ω_max = "
                                                    f"{robot.omega_max:.6g} rad/s, got {m:g}"))
    largest = d / (2.0 + a)
    if m > largest:
        out.append(Problem(source, "mpc.qp.margin", f"must be at most β_max·Ts/(2 + D/2) = {largest:.6g} so that every QP "
                                                    f"of the run has a solution (docs/mpc.md), got {m:g}"))
    tolerance = qs.eps_abs + qs.eps_rel * max(robot.s_max, robot.omega_max, d)
    if m < tolerance:
        out.append(Problem(source, "mpc.qp.margin", f"must be at least OSQP's tolerance eps_abs + eps_rel·max(S_max, Ω_max, "
                                                    f"β_max·Ts) = {tolerance:.3g}, so solutions keep the robot's limits; "
                                                    f"got {m:g}"))
    if not out and first_move_slack(start, robot, ts, m) < 0:
        v, w = 0.5 * (start[0] + start[1]), (start[0] - start[1]) / robot.axle_length
        out.append(Problem(source, start_key, f"wheel speeds ({start[0]:g}, {start[1]:g}) m/s (v = {v:.6g} m/s, "
                                              f"ω = {w:.6g} rad/s) are too far outside |v| ≤ {robot.s_max:g} m/s, "
                                              f"|ω| ≤ {robot.omega_max:.6g} rad/s to get back within one step of "
                                              f"β_max·Ts = {d:.6g} m/s: the first QP has no solution"))
    return out


@dataclass(frozen=True)
class Solution:
    """One solve: the decision vector (None if none), OSQP's status value and text, iterations."""

    x: np.ndarray | None
    status: int
    text: str
    iterations: int

    @property
    def solved(self) -> bool:
        return self.x is not None and self.status in ACCEPTED


class BoxQP:
    """min ½ Uᵀ P U + qᵀ U  s.t.  l ≤ A U ≤ u, set up once in OSQP, updated every step."""

    def __init__(self, h: int, axle_length: float, qs: QPSettings):
        self.n = 2 * h
        pattern, self._rows, self._cols = dense_upper_csc(self.n)
        self._solver = osqp.OSQP()
        self._solver.setup(pattern, np.zeros(self.n), constraint_matrix(h, axle_length), -np.ones(4 * h),
                           np.ones(4 * h), eps_abs=qs.eps_abs, eps_rel=qs.eps_rel, max_iter=qs.max_iter,
                           polishing=qs.polish, warm_starting=qs.warm_start, verbose=False)

    def solve(self, p: np.ndarray, q: np.ndarray, low: np.ndarray, up: np.ndarray,
              warm: np.ndarray | None = None) -> Solution:
        """Solve with Hessian ``p`` (dense, symmetric), gradient ``q`` and bounds; invalid data is a
        failed :class:`Solution` (OSQP never sees it)."""
        px = p[self._rows, self._cols]
        if not (np.isfinite(px).all() and np.isfinite(q).all() and np.isfinite(low).all() and np.isfinite(up).all()):
            return Solution(None, 0, "not run: the QP data are not finite", 0)
        if (low > up).any():
            return Solution(None, 0, "not run: a lower bound is above its upper bound", 0)
        self._solver.update(Px=px, q=q, l=low, u=up)
        if warm is not None:
            self._solver.warm_start(x=warm)
        res = self._solver.solve(raise_error=False)
        status = int(res.info.status_val)
        x = np.asarray(res.x, dtype=float) if status in ACCEPTED else None
        return Solution(x, status, str(res.info.status), int(res.info.iter))
