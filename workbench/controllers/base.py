"""What every controller is and what its factory gets: the :class:`Controller` protocol and the
:class:`ControllerContext`. Kept apart from the registry so that controller modules, the
registry and the package's ``__init__`` import each other in one direction only."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Protocol, runtime_checkable

if TYPE_CHECKING:   # annotations only: importing the registry stays cheap (the CLI's --help reads it)
    from workbench.robot import Pose, RobotParams
    from workbench.trajectory import Reference, RefPoint


@runtime_checkable
class Controller(Protocol):
    """What the simulation loop needs from a tracking law.

    - ``reset()`` returns it to its initial state;
    - ``step(t, state, reference) -> (v, omega)`` computes the command [m/s, rad/s] from the time
      [s], the measured :class:`~workbench.robot.Pose` and the :class:`~workbench.trajectory.RefPoint`;
    - ``diagnostic_names`` (tuple) and ``diagnostics`` (dict of the last step's values) expose
      per-step internals, written to ``steps.csv`` as ``diag_<name>`` columns;
    - ``params`` is a JSON-ready dict of everything that determines the controller (gains, file
      hashes, engine), recorded in ``runs.csv`` and hashed into the run id.

    Optional: ``stateless = True``, or ``memory_names`` with ``memory()``/``set_memory()`` (what
    the law remembers between samples; needed by :mod:`workbench.iosys`), and ``model(k)`` with
    ``command_gain(k)`` (its own linearisation, used by :mod:`workbench.stability`).
    """

    name: str
    params: dict[str, Any]
    diagnostic_names: tuple[str, ...]
    diagnostics: dict[str, float]

    def reset(self) -> None: ...

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]: ...


@dataclass(frozen=True)
class ControllerContext:
    """What a controller factory gets: the robot, the sample time [s], the sampled reference, the
    user's options for this controller (``--set``, ``--rulebase``, ``--mpc`` …, or objects given
    in Python) and the wheel-centre speeds (right, left) [m/s] the run starts with."""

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


#: A controller factory: the context of one run → a built controller.
Factory = Callable[[ControllerContext], Controller]
