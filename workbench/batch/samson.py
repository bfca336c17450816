"""The Samson-type law over B runs, each with its own ζ and g (:class:`workbench.controllers.classical.Samson`):
k = 2ζ√(ω_r² + g v_r²), v = v_r cos e3 + k e1, ω = ω_r + g v_r (sin e3/e3) e2 + k e3."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from workbench.batch.kernel import RefArrays, per_run
from workbench.batch.plant import errors
from workbench.errors import SimulationError


class SamsonKernel:
    """Batched Samson law; records the scheduled gain k as the diagnostic ``gain``."""

    diagnostic_names: tuple[str, ...] = ("gain",)

    def __init__(self, controllers: Sequence[Any]):
        self.zeta = per_run(controllers, lambda c: c.gains.zeta)
        self.g = per_run(controllers, lambda c: c.gains.g)
        self.failures: dict[int, SimulationError] = {}

    def step(self, k: int, r: RefArrays, x: np.ndarray, y: np.ndarray,
             theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Commands (v [m/s], ω [rad/s]) of every run, and the gain."""
        e1, e2, e3 = errors(r.x, r.y, r.theta, x, y, theta)
        vr, wr, g = r.v, r.omega, self.g
        gain = 2.0 * self.zeta * np.sqrt(wr * wr + g * vr * vr)
        turning = np.abs(e3) > 1e-9
        sinc = np.where(turning, np.sin(e3) / np.where(turning, e3, 1.0), 1.0)
        return vr * np.cos(e3) + gain * e1, wr + g * vr * sinc * e2 + gain * e3, {"gain": gain}
