"""Constrained Klančar–Škrjanc MPC (not in the paper): actuator limits inside the optimisation.

Same prediction and cost as :mod:`workbench.mpc.closed_form`; the decision vector is
U = (u1, u2) over the horizon, with the command v_j = v_ff,j − u1_j, ω_j = ω_ff,j − u2_j and the
wheel-centre speeds s_R,L = v ± ω·D/2 (Eq. 5). For every j = 0 … h−1:

- |v_j| ≤ S_max and |ω_j| ≤ Ω_max (what Eq. 9 would otherwise enforce afterwards);
- |s_R,j − s_R,j−1| ≤ β_max·Ts and the same for s_L (Eq. 10), s_{−1} being the wheel speeds of
  the previous command (the controller's own; it never leaves the feasible set).

For j = 0 the feedforward is exact (v_ff = v_r cos e3 …); for j ≥ 1 it is taken at e3 = 0 (the
linearisation the prediction already makes). All bounds are tightened by ``qp.margin`` so the
solver's tolerance never shows as a violation. The QP
min ½ Uᵀ (2H) U − (2c)ᵀ U  s.t.  l ≤ A U ≤ u  (H, c from :func:`hessian_and_gradient`) is set up
once in OSQP (fixed sparsity pattern) and updated and warm-started every step with the previous
solution shifted by one sample. Status and iterations go into the diagnostics; if OSQP does not
report "solved", the closed-form command passed through Eqs. 9–10 is applied instead and
``qp_fallback`` is 1.
"""

from __future__ import annotations

import numpy as np
import osqp
import scipy.sparse as sparse

from workbench.controllers.mpc import MPC
from workbench.limits import apply_limits
from workbench.mpc.closed_form import hessian_and_gradient
from workbench.mpc.settings import MPCSettings
from workbench.robot import Pose, RobotParams
from workbench.tracking import tracking_error
from workbench.trajectory import Reference, RefPoint

#: OSQP status values accepted as a solution (1 solved, 2 solved inaccurate).
ACCEPTED = (1, 2)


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


class ConstrainedMPC(MPC):
    """MPC with |v| ≤ S_max, |ω| ≤ Ω_max and the wheel-acceleration limit inside an OSQP QP."""

    name = "mpc_qp"
    stateless = False   # warm start and the wheel speeds it plans from are memory (no iosys block yet)
    diagnostic_names: tuple[str, ...] = ("u1", "u2", "qp_status", "qp_iterations", "qp_fallback")

    def __init__(self, settings: MPCSettings, reference: Reference, ts: float, robot: RobotParams,
                 hashes: dict[str, str] | None = None, initial_wheel_speeds: tuple[float, float] = (0.0, 0.0)):
        super().__init__(settings, reference, ts, hashes)
        qs = settings.qp
        self._start = tuple(qs.initial_wheel_speeds) if qs.initial_wheel_speeds is not None else tuple(initial_wheel_speeds)
        self.robot = robot
        self.params.update({"s_max": robot.s_max, "omega_max": robot.omega_max,
                            "max_wheel_acceleration": robot.max_wheel_acceleration, "axle_length": robot.axle_length})
        h = self._h
        self._half = 0.5 * robot.axle_length
        self._v_lim = robot.s_max - qs.margin
        self._w_lim = robot.omega_max - qs.margin
        self._dmax = robot.max_wheel_acceleration * ts
        self._d_lim = self._dmax - qs.margin
        pattern, self._rows, self._cols = dense_upper_csc(2 * h)
        self._solver = osqp.OSQP()
        self._solver.setup(pattern, np.zeros(2 * h), constraint_matrix(h, robot.axle_length),
                           -np.ones(4 * h), np.ones(4 * h), eps_abs=qs.eps_abs, eps_rel=qs.eps_rel,
                           max_iter=qs.max_iter, polishing=qs.polish, warm_starting=qs.warm_start, verbose=False)
        self.reset()

    def reset(self) -> None:
        """Back to the initial wheel speeds; no warm start."""
        self.diagnostics = {}
        self._prev = self._start
        self._last: np.ndarray | None = None

    def _bounds(self, k: int, v0: float, w0: float) -> tuple[np.ndarray, np.ndarray]:
        h, n = self._h, len(self._v)
        idx = np.minimum(np.arange(k, k + h), n - 1)
        vff, wff = self._v[idx].copy(), self._w[idx].copy()
        vff[0], wff[0] = v0, w0
        a_r = vff + self._half * wff                 # wheel speeds at u = 0
        a_l = vff - self._half * wff
        d_r = np.diff(a_r, prepend=self._prev[0])
        d_l = np.diff(a_l, prepend=self._prev[1])
        centre = np.concatenate((vff, wff, d_r, d_l))
        width = np.concatenate((np.full(h, self._v_lim), np.full(h, self._w_lim), np.full(2 * h, self._d_lim)))
        return centre - width, centre + width

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]:
        """Command (v [m/s], ω [rad/s]) from the constrained first move."""
        k = reference.k
        e1, e2, e3, _, _ = tracking_error(state.x, state.y, state.theta, reference.x, reference.y, reference.theta)
        e = np.array((e1, e2, e3))
        v0, w0 = self._ff(reference.v, reference.omega, e3)
        a, b = self.model(k)
        hess, grad = hessian_and_gradient(a, b, self._q, self._r, self._f_r, e)
        low, up = self._bounds(k, v0, w0)
        self._solver.update(Px=2.0 * hess[self._rows, self._cols], q=-2.0 * grad, l=low, u=up)
        if self._last is not None and self.settings.qp.warm_start:
            self._solver.warm_start(x=np.concatenate((self._last[2:], self._last[-2:])))
        res = self._solver.solve(raise_error=False)
        status, fallback = int(res.info.status_val), 0.0
        if status in ACCEPTED:
            self._last = np.asarray(res.x, dtype=float)
            v, w = v0 - float(self._last[0]), w0 - float(self._last[1])
            if not self._feasible(v, w):
                v, w, fallback = *self._limited(v, w), 1.0
        else:
            self._last = None
            u = np.linalg.solve(hess, grad)
            v, w, fallback = *self._limited(v0 - float(u[0]), w0 - float(u[1])), 1.0
        self._prev = (v + self._half * w, v - self._half * w)
        self.diagnostics = {"u1": v0 - v, "u2": w0 - w, "qp_status": float(status),
                            "qp_iterations": float(res.info.iter), "qp_fallback": fallback}
        return v, w

    def _feasible(self, v: float, w: float) -> bool:
        r, l = v + self._half * w, v - self._half * w
        return (abs(v) <= self.robot.s_max and abs(w) <= self.robot.omega_max
                and abs(r - self._prev[0]) <= self._dmax and abs(l - self._prev[1]) <= self._dmax)

    def _limited(self, v: float, w: float) -> tuple[float, float]:
        lim = apply_limits(v, w, self._prev[0], self._prev[1], self.robot.s_max, self.robot.omega_max,
                           self._d_lim, self.robot.axle_length)
        return lim.v, lim.omega
