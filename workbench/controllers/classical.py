"""Classical tracking laws kept as permanent baselines (REFERENCE.md).

- Kanayama et al. (ICRA 1990): v = v_r cos e3 + K_x e1, ω = ω_r + v_r (K_y e2 + K_θ sin e3),
  with Lyapunov function V = (e1² + e2²)/2 + (1 − cos e3)/K_y. The linearised lateral loop is
  s² + v_r K_θ s + v_r² K_y: critically damped at K_θ = 2√K_y, and *unstable* when v_r < 0
  (the law was published for forward motion). Our default therefore damps with |v_r|:
  ω = ω_r + v_r K_y e2 + |v_r| K_θ sin e3, which is Kanayama's law wherever v_r ≥ 0 and keeps the
  loop stable when a reference reverses (Eq. 30's cusps). ``signed_damping = true`` gives the
  literal formula.
- Samson-type nonlinear law: v = v_r cos e3 + K_x e1, ω = ω_r + K_y v_r (sin e3/e3) e2 + K_θ e3,
  with K_x = K_θ = 2ζ√(ω_r² + g v_r²) and K_y = g (textbook ζ = 0.9, g = 85).
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import Field

from workbench.controllers.base import ControllerContext
from workbench.controllers.registry import ControllerType
from workbench.files import Definition, validate
from workbench.robot import Pose
from workbench.tracking import tracking_error
from workbench.trajectory import RefPoint


class KanayamaGains(Definition):
    """Kanayama gains. Defaults (our choice for this 0.5 m/s robot): K_x = 2 1/s, K_y = 50 1/m²,
    K_θ = 2√K_y ≈ 14.14 1/m (critical damping of the linearised lateral loop)."""

    kx: float = Field(2.0, gt=0, description="K_x [1/s]")
    ky: float = Field(50.0, gt=0, description="K_y [1/m²]")
    ktheta: float = Field(2.0 * math.sqrt(50.0), gt=0, description="K_θ [1/m]")
    signed_damping: bool = Field(False, description="true: literal v_r K_θ sin e3 (unstable when v_r < 0); false: |v_r| K_θ sin e3")


class SamsonGains(Definition):
    """Samson-law tuning: damping ζ and gain g (textbook values 0.9 and 85)."""

    zeta: float = Field(0.9, gt=0, description="damping ζ [-]")
    g: float = Field(85.0, gt=0, description="gain g [1/m²]")


class Kanayama:
    """Kanayama (1990) tracking law; see the module docstring."""

    name = "kanayama"
    stateless = True
    batch_kernel = "workbench.batch.kanayama:KanayamaKernel"   # B runs at once (workbench.batch)
    diagnostic_names: tuple[str, ...] = ()

    def __init__(self, gains: KanayamaGains):
        self.gains = gains
        self.params: dict[str, Any] = gains.model_dump()
        self.diagnostics: dict[str, float] = {}
        self._k = (gains.kx, gains.ky, gains.ktheta)
        self._signed = gains.signed_damping

    def reset(self) -> None:
        """Stateless: nothing to reset."""

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]:
        """Command (v [m/s], ω [rad/s]) from the tracking error."""
        e1, e2, e3, _, _ = tracking_error(state.x, state.y, state.theta, reference.x, reference.y, reference.theta)
        kx, ky, kth = self._k
        vr = reference.v
        damp = vr if self._signed else abs(vr)
        return vr * math.cos(e3) + kx * e1, reference.omega + vr * ky * e2 + damp * kth * math.sin(e3)


class Samson:
    """Samson-type nonlinear tracking law with speed-scheduled gains; see the module docstring."""

    name = "samson"
    stateless = True
    batch_kernel = "workbench.batch.samson:SamsonKernel"   # B runs at once (workbench.batch)
    diagnostic_names: tuple[str, ...] = ("gain",)

    def __init__(self, gains: SamsonGains):
        self.gains = gains
        self.params: dict[str, Any] = gains.model_dump()
        self.diagnostics: dict[str, float] = {}

    def reset(self) -> None:
        """Stateless: nothing to reset."""
        self.diagnostics = {}

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]:
        """Command (v [m/s], ω [rad/s]) from the tracking error."""
        e1, e2, e3, _, _ = tracking_error(state.x, state.y, state.theta, reference.x, reference.y, reference.theta)
        vr, wr = reference.v, reference.omega
        g = self.gains.g
        k = 2.0 * self.gains.zeta * math.sqrt(wr * wr + g * vr * vr)
        sinc = math.sin(e3) / e3 if abs(e3) > 1e-9 else 1.0
        self.diagnostics["gain"] = k
        return vr * math.cos(e3) + k * e1, wr + g * vr * sinc * e2 + k * e3


def make_kanayama(ctx: ControllerContext) -> Kanayama:
    """Factory: Kanayama law with gains from ``ctx.options`` (``kx``, ``ky``, ``ktheta``)."""
    return Kanayama(validate(KanayamaGains, dict(ctx.options), ctx.source))


def make_samson(ctx: ControllerContext) -> Samson:
    """Factory: Samson law with ``zeta`` and ``g`` from ``ctx.options``."""
    return Samson(validate(SamsonGains, dict(ctx.options), ctx.source))


KANAYAMA = ControllerType("kanayama", make_kanayama, KanayamaGains,
                          summary="Kanayama et al. (1990) tracking law, heading damped with |v_r| (baseline)")
SAMSON = ControllerType("samson", make_samson, SamsonGains,
                        summary="Samson-type nonlinear law with speed-scheduled gains (baseline)")
