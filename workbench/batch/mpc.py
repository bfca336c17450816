"""The paper's closed-form MPC over B runs (:class:`workbench.controllers.mpc.MPC`).

The horizon gain L(k) (U* = L e(k), Eqs. 26–29) depends on the reference and the settings, not
on the state, so it is computed once per distinct controller and sample, not per run: the
distinct controllers' A(k+i), B(k+i) are stacked and their Hessians solved in one batched
``numpy.linalg.solve`` (:func:`horizon_gains`). Each run then applies the first move of its own
controller's L to its own error, u = L[:2] e (a stacked product, rounded as the one-run product),
and the command is feedforward − u.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from workbench.batch.kernel import RefArrays, distinct
from workbench.batch.plant import errors
from workbench.errors import SimulationError
from workbench.mpc.closed_form import decay_powers

#: The feedforward laws of :mod:`workbench.mpc.feedforward`, elementwise: (v_r, ω_r, e3) → (v_ff, ω_ff).
FEEDFORWARD = {
    "klancar": lambda vr, wr, e3: (vr * np.cos(e3), wr),
    "paper_eq19": lambda vr, wr, e3: (vr, wr * np.cos(e3)),
}


def refuse_feedforward(controllers: Sequence[Any]) -> str:
    """Why the controllers' feedforward cannot be batched ("" if it can)."""
    unknown = sorted({c.settings.feedforward for c in controllers} - set(FEEDFORWARD))
    return f"no batched feedforward {', '.join(unknown)}" if unknown else ""


def feedforward(names: Sequence[str], r: RefArrays, e3: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(v_ff, ω_ff) of every run by its own feedforward law ``names[i]``."""
    if len(set(names)) == 1:
        v, w = FEEDFORWARD[names[0]](r.v, r.omega, e3)
        return np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    v, w = np.empty_like(e3), np.empty_like(e3)
    for name in set(names):
        idx = np.array([i for i, n in enumerate(names) if n == name])
        v[idx], w[idx] = FEEDFORWARD[name](r.v[idx], r.omega[idx], e3[idx])
    return v, w


def stacked_predictions(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`workbench.mpc.closed_form.stacked_prediction` for U systems at once: A (U, h, 3, 3),
    B (U, h, 3, 2) → F (U, 3h, 3), G (U, 3h, 2h)."""
    u, h = a.shape[:2]
    m = np.zeros((u, h, 3, 3 + 2 * h))
    row = np.zeros((u, 3, 3 + 2 * h))
    row[:, :, :3] = np.eye(3)
    for i in range(h):
        row = a[:, i] @ row
        row[:, :, 3 + 2 * i: 5 + 2 * i] = b[:, i]
        m[:, i] = row
    m2 = m.reshape(u, 3 * h, 3 + 2 * h)
    return m2[:, :, :3], m2[:, :, 3:]


def horizon_gains(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, f_r: np.ndarray) -> np.ndarray:
    """:func:`workbench.mpc.closed_form.horizon_gain` for U systems: L (U, 2h, 3) from A, B as in
    :func:`stacked_predictions`, Q (U, 3, 3), R (U, 2, 2), F_r (U, 3h, 3); one batched solve."""
    u, h = a.shape[:2]
    f, g = stacked_predictions(a, b)
    qg = (q[:, None] @ g.reshape(u, h, 3, 2 * h)).reshape(u, 3 * h, 2 * h)
    hess = np.swapaxes(g, 1, 2) @ qg
    idx = np.arange(h)
    hess.reshape(u, h, 2, h, 2)[:, idx, :, idx, :] += r[None]
    return np.linalg.solve(hess, np.swapaxes(qg, 1, 2) @ (f_r - f))


class FeedforwardKernel:
    """What the MPC and LQR kernels share: the runs' feedforward laws (from the MPC settings) and
    the refusal of a feedforward without an elementwise twin here."""

    def __init__(self, controllers: Sequence[Any]):
        self.b = len(controllers)
        self.ff = [c.settings.feedforward for c in controllers]
        self.failures: dict[int, SimulationError] = {}

    @staticmethod
    def refuse(controllers: Sequence[Any]) -> str:
        """Why these controllers cannot be batched ("" if they can)."""
        return refuse_feedforward(controllers)


class MPCKernel(FeedforwardKernel):
    """Batched closed-form MPC; diagnostics u1, u2 as the one-run law records them."""

    diagnostic_names: tuple[str, ...] = ("u1", "u2")

    def __init__(self, controllers: Sequence[Any]):
        super().__init__(controllers)
        by_h: dict[int, list[tuple[Any, np.ndarray]]] = {}
        for c, idx in distinct(controllers):
            by_h.setdefault(c.settings.horizon, []).append((c, idx))
        self.groups = []
        for h, members in by_h.items():
            mats = [c.settings.matrices() for c, _ in members]
            q, r = np.stack([m[0] for m in mats]), np.stack([m[1] for m in mats])
            f_r = np.stack([decay_powers(m[2], h) for m in mats])
            self.groups.append((members, q, r, f_r))

    def step(self, k: int, r: RefArrays, x: np.ndarray, y: np.ndarray,
             theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Commands (v [m/s], ω [rad/s]) of every run, and u1, u2."""
        e1, e2, e3 = errors(r.x, r.y, r.theta, x, y, theta)
        gain = np.empty((self.b, 2, 3))
        for members, q, rr, f_r in self.groups:
            models = [c.model(k) for c, _ in members]
            big = horizon_gains(np.stack([m[0] for m in models]), np.stack([m[1] for m in models]), q, rr, f_r)
            for (_, idx), lk in zip(members, big):
                gain[idx] = lk[:2]
        # one (2, 3) @ (3,) product per run, as the one-run law computes L[:2] @ e (same rounding)
        u = (gain @ np.stack([e1, e2, e3], axis=1)[:, :, None])[:, :, 0]
        u1, u2 = u[:, 0], u[:, 1]
        v_ff, w_ff = feedforward(self.ff, r, e3)
        return v_ff - u1, w_ff - u2, {"u1": u1, "u2": u2}
