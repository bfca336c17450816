"""An example controller plug-in: a Kanayama-form tracking law whose lateral term is bounded.

The law (tracking errors e1 along, e2 across the robot, e3 heading; reference speeds v_r, ω_r)::

    v = v_r cos e3 + k_x e1
    ω = ω_r + v_r k_y e_max tanh(e2 / e_max) + |v_r| k_θ sin e3

For |e2| ≪ e_max it is Kanayama's law (same linearisation, same frozen-time poles); far from the
path the lateral correction saturates at v_r k_y e_max instead of growing with e2, which keeps
the turn-rate command inside the actuator limits from large start errors.

How a plug-in is made (the workbench's side is ``workbench.controllers.registry``):

1. the options, a pydantic model: names, types, one documented default each (``--set
   bounded.kx=3`` and ``[controllers.options]`` are validated against it);
2. the controller: ``name``, ``params`` (JSON-ready, recorded with every run), ``diagnostic_names``
   and ``diagnostics``, ``reset()`` and ``step(t, pose, reference) -> (v, ω)``;
3. the factory ``make(ctx)``, which gets a ``workbench.controllers.ControllerContext`` (robot,
   sample time, the sampled reference, the user's options);
4. a ``ControllerType`` naming them, registered under the ``workbench.controllers`` entry-point
   group in ``pyproject.toml``. Without installing, ``--controller my_controller:make`` works too
   with this folder on ``PYTHONPATH``.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from workbench.controllers import ControllerContext, ControllerType
from workbench.errors import InputError, Problem
from workbench.tracking import tracking_error

__all__ = ["BOUNDED", "BoundedGains", "BoundedLaw", "make"]


class BoundedGains(BaseModel):
    """Gains of the bounded law (Kanayama's defaults, and the saturation distance)."""

    model_config = ConfigDict(extra="forbid")

    kx: float = Field(2.0, gt=0, description="K_x [1/s]")
    ky: float = Field(50.0, gt=0, description="K_y [1/m²]")
    ktheta: float = Field(2.0 * math.sqrt(50.0), gt=0, description="K_θ [1/m]")
    e_max: float = Field(0.1, gt=0, description="lateral error [m] at which the lateral term saturates")


class BoundedLaw:
    """The bounded law; see the module docstring."""

    name = "bounded"
    diagnostic_names: tuple[str, ...] = ("lateral_term",)

    def __init__(self, gains: BoundedGains):
        self.gains = gains
        self.params: dict[str, Any] = gains.model_dump()
        self.diagnostics: dict[str, float] = {}

    def reset(self) -> None:
        """Stateless: nothing to reset."""
        self.diagnostics = {}

    def step(self, t: float, state: Any, reference: Any) -> tuple[float, float]:
        """Command (v [m/s], ω [rad/s]) from the tracking error."""
        g = self.gains
        e1, e2, e3, _, _ = tracking_error(state.x, state.y, state.theta, reference.x, reference.y, reference.theta)
        vr = reference.v
        lateral = vr * g.ky * g.e_max * math.tanh(e2 / g.e_max)
        self.diagnostics = {"lateral_term": lateral}
        return vr * math.cos(e3) + g.kx * e1, reference.omega + lateral + abs(vr) * g.ktheta * math.sin(e3)


def make(ctx: ControllerContext) -> BoundedLaw:
    """Factory: the law with the user's options, each problem located in ``ctx.source``."""
    from pydantic import ValidationError

    try:
        return BoundedLaw(BoundedGains.model_validate(dict(ctx.options)))
    except ValidationError as exc:
        raise InputError([Problem(ctx.source, ".".join(str(p) for p in e["loc"]), e["msg"]) for e in exc.errors()]) from None


BOUNDED = ControllerType("bounded", make, BoundedGains, summary="Kanayama-form law with a tanh-bounded lateral term (example plug-in)")
