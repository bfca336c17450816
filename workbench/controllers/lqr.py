"""LQR tracking baseline (not in the paper): the MPC's error model and weights, horizon h → ∞.

At every reference sample k the linearised tracking-error model is frozen at (v_r(k), ω_r(k))
and discretised exactly as the MPC's (:mod:`workbench.mpc.discrete`, the settings'
``discretisation``): e(k+1) = A(k) e(k) + B(k) u(k). python-control's ``control.dlqr`` gives

    K(k) = dlqr(A(k), B(k), Q, R),   u = −K(k) e minimises Σ eᵀ Q e + uᵀ R u,

and the command is the MPC's feedforward minus u: v = v_ff + K₁(k)·e, ω = ω_ff + K₂(k)·e.
Q, R, the feedforward and the discretisation are read from the MPC settings (same file, same
keys, same defaults: Q = diag(1, 40, 0.1), R = diag(1e-3, 1e-3)), so LQR and MPC differ only in
the horizon and in the MPC's desired decay A_r (the MPC steers towards A_r^i e(k); LQR towards 0).

Where (A(k), B(k)) is not stabilisable the Riccati equation has no solution: at v_r = ω_r = 0
exactly (a reference at rest) e2 cannot be influenced. There the gain of the nearest earlier
sample that has one is held (the first such sample's, at the start) and ``gain_held`` = 1 is
recorded; a reference that is never stabilisable is refused. Gains are computed once per run for
every sample (all at once by a doubling solver, checked, control.dlqr where it is not accepted:
:mod:`workbench.mpc.riccati`), so a step is one 2×3 product.
"""

from __future__ import annotations

from typing import Any

from pydantic import create_model

import numpy as np

from workbench.controllers.base import ControllerContext
from workbench.controllers.registry import ControllerType, FileOption
from workbench.errors import InputError, Problem
from workbench.mpc.discrete import DISCRETISATIONS
from workbench.mpc.feedforward import FEEDFORWARD
from workbench.mpc.riccati import gain_schedule
from workbench.mpc.settings import MPCSettings, load_settings
from workbench.robot import Pose
from workbench.tracking import tracking_error
from workbench.trajectory import Reference, RefPoint

#: The MPC settings keys that mean something to LQR (the others are horizon-specific).
LQR_KEYS = ("q", "r", "feedforward", "discretisation")

#: LQR's typed options: those keys of :class:`~workbench.mpc.settings.MPCSettings`, with their
#: one documented default each (validated by the MPC settings' own checks when built).
_LQR_FIELDS: dict[str, Any] = {k: (MPCSettings.model_fields[k].annotation, MPCSettings.model_fields[k]) for k in LQR_KEYS}
LQROptions = create_model("LQROptions", __doc__="The MPC settings keys LQR reads (Q, R, feedforward, discretisation).",
                          **_LQR_FIELDS)


class LQR:
    """Frozen-time discrete LQR along the reference; see the module docstring."""

    name = "lqr"
    stateless = True
    batch_kernel = "workbench.batch.lqr:LQRKernel"   # B runs at once (workbench.batch)
    diagnostic_names: tuple[str, ...] = ("u1", "u2", "gain_held")

    def __init__(self, settings: MPCSettings, reference: Reference, ts: float, hashes: dict[str, str] | None = None):
        self.settings = settings
        self.ts = ts
        self.params: dict[str, Any] = {**settings.model_dump(include=set(LQR_KEYS)), **(hashes or {})}
        self.diagnostics: dict[str, float] = {}
        q, r, _ = settings.matrices()
        self.gains, self.held = gain_schedule(reference.v, reference.omega, ts, q, r, settings.discretisation)
        self._ff = FEEDFORWARD[settings.feedforward]
        self._v = np.array(reference.v, dtype=float)
        self._w = np.array(reference.omega, dtype=float)

    def reset(self) -> None:
        """Forget the last step's diagnostics (the law is stateless)."""
        self.diagnostics = {}

    def command_gain(self, k: int) -> np.ndarray:
        """K (2, 3) = ∂(v, ω)/∂e at e = 0 (the frozen-time closed loop is A(k) − B(k) K)."""
        return self.gains[min(k, len(self.gains) - 1)]

    def model(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """A(k), B(k) of the frozen error model, shapes (1, 3, 3) and (1, 3, 2)."""
        k = min(k, len(self._v) - 1)
        return DISCRETISATIONS[self.settings.discretisation](self._v[k:k + 1], self._w[k:k + 1], self.ts)

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]:
        """Command (v [m/s], ω [rad/s]) = feedforward + K(k) e."""
        e1, e2, e3, _, _ = tracking_error(state.x, state.y, state.theta, reference.x, reference.y, reference.theta)
        g = self.gains[min(reference.k, len(self.gains) - 1)]
        u1 = -(g[0, 0] * e1 + g[0, 1] * e2 + g[0, 2] * e3)
        u2 = -(g[1, 0] * e1 + g[1, 1] * e2 + g[1, 2] * e3)
        v_ff, w_ff = self._ff(reference.v, reference.omega, e3)
        self.diagnostics = {"u1": u1, "u2": u2, "gain_held": float(self.held[min(reference.k, len(self.held) - 1)])}
        return v_ff - u1, w_ff - u2


def make_lqr(ctx: ControllerContext) -> LQR:
    """Factory: LQR with Q, R, feedforward and discretisation from the MPC settings in ``ctx.options``
    (``settings`` file and the overrides ``q``, ``r``, ``feedforward``, ``discretisation``)."""
    options = dict(ctx.options)
    path = options.pop("settings", None)
    wrong = [k for k in options if k.split(".")[0] not in LQR_KEYS]
    if wrong:
        raise InputError([Problem(ctx.source, f"lqr.{k}", f"does not apply to LQR; valid: settings, {', '.join(LQR_KEYS)}")
                          for k in wrong])
    settings, hashes = load_settings(path, options, ctx.source)
    try:
        return LQR(settings, ctx.reference, ctx.ts, hashes)
    except ValueError as exc:
        raise InputError(Problem(ctx.source, "lqr", str(exc))) from None


LQR_TYPE = ControllerType("lqr", make_lqr, LQROptions, files={"settings": FileOption("mpc")},
                          summary="frozen-time discrete LQR (control.dlqr) on the MPC's model and weights: h → ∞")
