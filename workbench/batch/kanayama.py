"""Kanayama's law over B runs, each with its own gains (:class:`workbench.controllers.classical.Kanayama`):
v = v_r cos e3 + K_x e1, ω = ω_r + v_r K_y e2 + d K_θ sin e3, d = v_r or |v_r|."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from workbench.batch.kernel import RefArrays, per_run
from workbench.batch.plant import errors
from workbench.errors import SimulationError


class KanayamaKernel:
    """Batched Kanayama law."""

    diagnostic_names: tuple[str, ...] = ()

    def __init__(self, controllers: Sequence[Any]):
        self.kx = per_run(controllers, lambda c: c.gains.kx)
        self.ky = per_run(controllers, lambda c: c.gains.ky)
        self.kth = per_run(controllers, lambda c: c.gains.ktheta)
        self.signed = np.array([c.gains.signed_damping for c in controllers])
        self.failures: dict[int, SimulationError] = {}

    def step(self, k: int, r: RefArrays, x: np.ndarray, y: np.ndarray,
             theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Commands (v [m/s], ω [rad/s]) of every run."""
        e1, e2, e3 = errors(r.x, r.y, r.theta, x, y, theta)
        vr = r.v
        damp = np.where(self.signed, vr, np.abs(vr))
        return vr * np.cos(e3) + self.kx * e1, r.omega + vr * self.ky * e2 + damp * self.kth * np.sin(e3), {}
