"""Klančar–Škrjanc MPC tracking controllers: the paper's closed form and a constrained QP variant.

``mpc``: feedforward plus receding-horizon feedback on the linearised error model
(:mod:`workbench.mpc.closed_form`); A(k+i) from the known future reference speeds (or A(k) held,
``frozen_a``), desired decay A_r^i e(k), first move applied: v = v_ff − u1, ω = ω_ff − u2.
Actuator limits are left to the simulation loop (Eqs. 9–10).

``mpc_qp`` (not in the paper): the same prediction and cost with |v| ≤ S_max, |ω| ≤ Ω_max and
each wheel's change per sample ≤ β_max·Ts inside the optimisation (:mod:`workbench.mpc.qp`).

Options (``ctx.options``): ``settings`` (path of an ``[mpc]`` TOML file, optional) and any key of
:class:`workbench.mpc.settings.MPCSettings` (``--set mpc.horizon=8``, ``--set mpc_qp.qp.max_iter=100``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from workbench.controllers import ControllerContext
from workbench.mpc.closed_form import decay_powers, horizon_gain
from workbench.mpc.discrete import DISCRETISATIONS
from workbench.mpc.feedforward import FEEDFORWARD
from workbench.mpc.settings import MPCSettings, load_settings
from workbench.robot import Pose
from workbench.tracking import tracking_error
from workbench.trajectory import Reference, RefPoint


class MPC:
    """The paper's MPC (closed form, unconstrained); see the module docstring."""

    name = "mpc"
    stateless = True
    diagnostic_names: tuple[str, ...] = ("u1", "u2")

    def __init__(self, settings: MPCSettings, reference: Reference, ts: float, hashes: dict[str, str] | None = None):
        self.settings = settings
        self.ts = ts
        self.params: dict[str, Any] = {**settings.model_dump(exclude={"qp"} if type(self) is MPC else set()), **(hashes or {})}
        self.diagnostics: dict[str, float] = {}
        self._q, self._r, a_r = settings.matrices()
        self._h = settings.horizon
        self._f_r = decay_powers(a_r, self._h)
        self._ff = FEEDFORWARD[settings.feedforward]
        self._method = DISCRETISATIONS[settings.discretisation]
        self._v = np.array(reference.v, dtype=float)   # own copies: A(k+i) come from these
        self._w = np.array(reference.omega, dtype=float)

    def reset(self) -> None:
        """Forget the last step's diagnostics (the law itself is stateless)."""
        self.diagnostics = {}

    def model(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """A(k+i), B(k+i) for i = 0 … h−1 (h, 3, 3), (h, 3, 2) by the fast path; indices past the
        sampled reference repeat its last sample; ``frozen_a`` holds A(k)."""
        n = len(self._v)
        if self.settings.frozen_a:
            idx = np.full(self._h, min(k, n - 1))
        else:
            idx = np.minimum(np.arange(k, k + self._h), n - 1)
        return self._method(self._v[idx], self._w[idx], self.ts)

    def horizon_gain(self, k: int) -> np.ndarray:
        """L (2h, 3): U* = L e(k) at sample k."""
        a, b = self.model(k)
        return horizon_gain(a, b, self._q, self._r, self._f_r)

    def command_gain(self, k: int) -> np.ndarray:
        """K (2, 3) = ∂(v, ω)/∂e at e = 0: the linearised command is (v_r, ω_r) + K e, so the
        frozen-time closed loop is A(k) − B(k) K (used by :mod:`workbench.stability`)."""
        return -self.horizon_gain(k)[:2]

    def feedback(self, k: int, e: np.ndarray) -> np.ndarray:
        """u(k) = L[:2] e(k) [m/s, rad/s]."""
        return self.horizon_gain(k)[:2] @ e

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]:
        """Command (v [m/s], ω [rad/s]) = feedforward − first optimal move."""
        e1, e2, e3, _, _ = tracking_error(state.x, state.y, state.theta, reference.x, reference.y, reference.theta)
        u = self.feedback(reference.k, np.array((e1, e2, e3)))
        u1, u2 = float(u[0]), float(u[1])
        v_ff, w_ff = self._ff(reference.v, reference.omega, e3)
        self.diagnostics = {"u1": u1, "u2": u2}
        return v_ff - u1, w_ff - u2


def make_mpc(ctx: ControllerContext) -> MPC:
    """Factory: the paper's MPC from ``ctx.options`` (``settings`` file and overrides)."""
    settings, hashes = _settings(ctx)
    return MPC(settings, ctx.reference, ctx.ts, hashes)


def make_mpc_qp(ctx: ControllerContext) -> "MPC":
    """Factory: the constrained QP variant, with the robot's limits from ``ctx.robot``."""
    from workbench.mpc.qp import ConstrainedMPC

    settings, hashes = _settings(ctx)
    return ConstrainedMPC(settings, ctx.reference, ctx.ts, ctx.robot, hashes, ctx.initial_wheel_speeds)


def _settings(ctx: ControllerContext) -> tuple[MPCSettings, dict[str, str]]:
    options = dict(ctx.options)
    path = options.pop("settings", None)
    return load_settings(path, options, ctx.source)
