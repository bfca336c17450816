"""Klančar–Škrjanc MPC tracking controllers: the paper's closed form and a constrained QP variant.

``mpc``: feedforward plus receding-horizon feedback on the linearised error model
(:mod:`workbench.mpc.closed_form`); A(k+i) from the known future reference speeds (or A(k) held,
``frozen_a``), desired decay A_r^i e(k), first move applied: v = v_ff − u1, ω = ω_ff − u2.
Actuator limits are left to the simulation loop (Eqs. 9–10).

``mpc_qp`` (not in the paper): the same prediction and cost with |v| ≤ S_max, |ω| ≤ Ω_max and
each wheel's change per sample ≤ β_max·Ts inside the optimisation, solved by OSQP
(:mod:`workbench.mpc.qp`). Settings under which some QP of the run could have no solution are
refused when the controller is built; a QP OSQP does not solve within the robot's limits stops
the run with an error naming the step, OSQP's status and what to change (never a command
computed from a problem that was not solved).

Options (``ctx.options``): ``settings`` (path of an ``[mpc]`` TOML file, optional) and any key of
:class:`workbench.mpc.settings.MPCSettings` (``--set mpc.horizon=8``, ``--set mpc_qp.qp.max_iter=100``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from workbench.controllers.base import ControllerContext
from workbench.controllers.registry import ControllerType, FileOption
from workbench.errors import InputError, SimulationError
from workbench.mpc.closed_form import decay_powers, hessian_and_gradient, horizon_gain
from workbench.mpc.discrete import DISCRETISATIONS
from workbench.mpc.feedforward import FEEDFORWARD
from workbench.mpc.qp import BoxQP, feasibility_problems
from workbench.mpc.settings import MPCSettings, load_settings
from workbench.robot import Pose, RobotParams
from workbench.tracking import tracking_error
from workbench.trajectory import Reference, RefPoint


class MPC:
    """The paper's MPC (closed form, unconstrained); see the module docstring."""

    name = "mpc"
    stateless = True
    batch_kernel = "workbench.batch.mpc:MPCKernel"   # B runs at once (workbench.batch); not inherited by ConstrainedMPC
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


class ConstrainedMPC(MPC):
    """MPC with |v| ≤ S_max, |ω| ≤ Ω_max and the wheel-acceleration limit inside an OSQP QP.

    For j = 0 the feedforward is exact (v_ff = v_r cos e3 …); for j ≥ 1 it is taken at e3 = 0
    (the linearisation the prediction already makes). The QP
    min ½ Uᵀ (2H) U − (2c)ᵀ U (H, c from :func:`~workbench.mpc.closed_form.hessian_and_gradient`)
    is warm-started every step with the previous solution shifted by one sample. Status and
    iterations of every solve are diagnostics; a solve that fails raises
    :class:`~workbench.errors.SimulationError` (the run fails, located at its step)."""

    name = "mpc_qp"
    stateless = False   # warm start and the wheel speeds it plans from are memory (no iosys block yet)
    diagnostic_names: tuple[str, ...] = ("u1", "u2", "qp_status", "qp_iterations")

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
        self._qp_args = (h, robot.axle_length, qs)
        self.reset()

    def reset(self) -> None:
        """Back to the initial wheel speeds; no warm start. OSQP keeps its iterates and its adapted
        step size ρ between solves, so a fresh solver is set up: a run does not depend on the runs
        this controller made before it."""
        self._qp = BoxQP(*self._qp_args)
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
        v0, w0 = self._ff(reference.v, reference.omega, e3)
        a, b = self.model(k)
        hess, grad = hessian_and_gradient(a, b, self._q, self._r, self._f_r, np.array((e1, e2, e3)))
        low, up = self._bounds(k, v0, w0)
        warm = np.concatenate((self._last[2:], self._last[-2:])) if self._last is not None and self.settings.qp.warm_start else None
        sol = self._qp.solve(2.0 * hess, -2.0 * grad, low, up, warm)
        self.diagnostics = {"qp_status": float(sol.status), "qp_iterations": float(sol.iterations)}
        if not sol.solved or sol.x is None:
            raise SimulationError(f"mpc_qp: OSQP did not solve the QP at step {k} (t = {t:g} s): {sol.text} after "
                                  f"{sol.iterations} iteration(s); raise mpc.qp.max_iter or loosen mpc.qp.eps_abs/eps_rel")
        v, w = v0 - float(sol.x[0]), w0 - float(sol.x[1])
        if not self._feasible(v, w):
            raise SimulationError(f"mpc_qp: OSQP's solution at step {k} (t = {t:g} s, status {sol.text}) breaks a limit "
                                  f"by more than mpc.qp.margin = {self.settings.qp.margin:g}: (v, ω) = ({v:.6g}, {w:.6g}); "
                                  "raise the margin or tighten mpc.qp.eps_abs/eps_rel")
        self._last = sol.x
        self._prev = (v + self._half * w, v - self._half * w)
        self.diagnostics.update(u1=v0 - v, u2=w0 - w)
        return v, w

    def _feasible(self, v: float, w: float) -> bool:
        r, l = v + self._half * w, v - self._half * w
        return (abs(v) <= self.robot.s_max and abs(w) <= self.robot.omega_max
                and abs(r - self._prev[0]) <= self._dmax and abs(l - self._prev[1]) <= self._dmax)


def make_mpc(ctx: ControllerContext) -> MPC:
    """Factory: the paper's MPC from ``ctx.options`` (``settings`` file and overrides)."""
    settings, hashes = _settings(ctx)
    return MPC(settings, ctx.reference, ctx.ts, hashes)


def make_mpc_qp(ctx: ControllerContext) -> ConstrainedMPC:
    """Factory: the constrained QP variant, with the robot's limits from ``ctx.robot``; settings
    under which a QP of the run could have no solution are refused (located in ``ctx.source``)."""
    settings, hashes = _settings(ctx)
    qs = settings.qp
    given = qs.initial_wheel_speeds is not None
    start = (qs.initial_wheel_speeds[0], qs.initial_wheel_speeds[1]) if qs.initial_wheel_speeds is not None \
        else ctx.initial_wheel_speeds
    problems = feasibility_problems(qs, ctx.robot, ctx.ts, start, ctx.source,
                                    "mpc.qp.initial_wheel_speeds" if given else "initial.wheel_speeds (of the scenario)")
    if problems:
        raise InputError(problems)
    return ConstrainedMPC(settings, ctx.reference, ctx.ts, ctx.robot, hashes, ctx.initial_wheel_speeds)


def _settings(ctx: ControllerContext) -> tuple[MPCSettings, dict[str, str]]:
    options = dict(ctx.options)
    path = options.pop("settings", None)
    return load_settings(path, options, ctx.source)


#: The options naming files, shared by the MPC-settings controllers (mpc, mpc_qp, lqr).
SETTINGS_FILE = {"settings": FileOption("mpc")}

MPC_TYPE = ControllerType("mpc", make_mpc, MPCSettings, files=SETTINGS_FILE,
                          summary="Klančar–Škrjanc MPC, closed form (paper section 5)")
MPC_QP_TYPE = ControllerType("mpc_qp", make_mpc_qp, MPCSettings, files=SETTINGS_FILE,
                             summary="the same MPC with the actuator limits inside an OSQP QP")
