"""Controllers: the protocol every tracking law follows, and the registry of names.

A controller is built once per run from a :class:`ControllerContext` and then stepped:

- ``reset()`` returns it to its initial state;
- ``step(t, state, reference) -> (v, omega)`` computes the command [m/s, rad/s] from the time
  [s], the measured :class:`~workbench.robot.Pose` and the :class:`~workbench.trajectory.RefPoint`;
- ``diagnostic_names`` (tuple) and ``diagnostics`` (dict of the last step's values) expose
  per-step internals, written to ``steps.csv`` as ``diag_<name>`` columns;
- ``params`` is a JSON-ready dict of everything that determines the controller (gains, file
  hashes, engine), recorded in ``runs.csv`` and hashed into the run id.

The registry maps a name to ``"module:factory"`` so that importing it costs nothing; an unknown
name fails with the list of valid ones.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, runtime_checkable

from workbench.errors import InputError, Problem, unknown_name
from workbench.robot import Pose, RobotParams
from workbench.trajectory import Reference, RefPoint


@runtime_checkable
class Controller(Protocol):
    """What the simulation loop needs from a tracking law."""

    name: str
    params: dict[str, Any]
    diagnostic_names: tuple[str, ...]
    diagnostics: dict[str, float]

    def reset(self) -> None: ...

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]: ...


@dataclass(frozen=True)
class ControllerContext:
    """What a controller factory gets: the robot, the sample time [s], the sampled reference, the
    user's options for this controller (``--set``, ``--rulebase``, ``--mpc`` …) and the wheel-centre
    speeds (right, left) [m/s] the run starts with."""

    robot: RobotParams
    ts: float
    reference: Reference
    options: dict[str, Any] = field(default_factory=dict)
    source: str = "argument --set"
    initial_wheel_speeds: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def for_scenario(cls, scenario: Any, reference: Reference, options: dict[str, Any] | None = None,
                     source: str = "argument --set") -> "ControllerContext":
        """The context of a run of ``scenario`` (a :class:`~workbench.scenario.Scenario`): its robot,
        sample time and initial wheel speeds."""
        right, left = scenario.initial.wheel_speeds
        return cls(scenario.robot, scenario.simulation.ts, reference, dict(options or {}), source, (right, left))


Factory = Callable[[ControllerContext], Controller]

#: name → "module:factory"; later modules add their controllers here.
CONTROLLERS: dict[str, str] = {
    "kanayama": "workbench.controllers.classical:make_kanayama",
    "samson": "workbench.controllers.classical:make_samson",
    "fuzzy": "workbench.controllers.fuzzy:make_fuzzy",
    "mpc": "workbench.controllers.mpc:make_mpc",
    "mpc_qp": "workbench.controllers.mpc:make_mpc_qp",
    "lqr": "workbench.controllers.lqr:make_lqr",
}


def available() -> list[str]:
    """Names of the controllers whose module is installed."""
    out = []
    for name, target in CONTROLLERS.items():
        if importlib.util.find_spec(target.split(":")[0]) is not None:
            out.append(name)
    return out


def factory(name: str, source: str = "argument --controller") -> Factory:
    """The factory registered under ``name``; unknown names list the valid ones."""
    valid = available()
    if name not in valid:
        raise InputError(Problem(source, "", unknown_name("controller", name, valid)))
    module, func = CONTROLLERS[name].split(":")
    return getattr(importlib.import_module(module), func)  # type: ignore[no-any-return]


def build(name: str, ctx: ControllerContext) -> Controller:
    """Build controller ``name`` for one run."""
    return factory(name)(ctx)
