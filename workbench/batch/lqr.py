"""The frozen-time LQR over B runs (:class:`workbench.controllers.lqr.LQR`): each run's gain
schedule K(k) (computed once per controller by python-control), u = −K(k) e, command =
feedforward − u, written term by term as the one-run law so the sums round alike."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from workbench.batch.kernel import RefArrays, distinct
from workbench.batch.mpc import FeedforwardKernel, feedforward
from workbench.batch.plant import errors


class LQRKernel(FeedforwardKernel):
    """Batched LQR; diagnostics u1, u2 and gain_held as the one-run law records them."""

    diagnostic_names: tuple[str, ...] = ("u1", "u2", "gain_held")

    def __init__(self, controllers: Sequence[Any]):
        super().__init__(controllers)
        self.groups = distinct(controllers)

    def step(self, k: int, r: RefArrays, x: np.ndarray, y: np.ndarray,
             theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Commands (v [m/s], ω [rad/s]) of every run, and u1, u2, gain_held."""
        e1, e2, e3 = errors(r.x, r.y, r.theta, x, y, theta)
        g = np.empty((2, 3, self.b))
        held = np.empty(self.b)
        for c, idx in self.groups:
            j = min(k, len(c.gains) - 1)
            g[:, :, idx] = c.gains[j][:, :, None]
            held[idx] = float(c.held[min(k, len(c.held) - 1)])
        u1 = -(g[0, 0] * e1 + g[0, 1] * e2 + g[0, 2] * e3)
        u2 = -(g[1, 0] * e1 + g[1, 1] * e2 + g[1, 2] * e3)
        v_ff, w_ff = feedforward(self.ff, r, e3)
        return v_ff - u1, w_ff - u2, {"u1": u1, "u2": u2, "gain_held": held}

