"""Scenario files (``scenarios/*.toml``): trajectory, sampling, initial state, robot and limits.

Layout (every key has a documented default except ``trajectory.name``)::

    name = "paper"                      # defaults to the file name
    description = "..."
    [trajectory]                        # see workbench.trajectory for each trajectory's keys
    name = "paper_eq30"
    direction = "reverse"               # or "forward"
    [simulation]
    ts = 0.1                            # sample time [s]
    duration = 30.0                     # [s]; steps k = 0 … round(duration/ts), inclusive
    integrator = "arc"                  # arc (exact), euler, rk4
    [initial]
    pose = [1.1, 0.8, 0.0]              # x [m], y [m], theta [rad]
    wheel_speeds = [0.0, 0.0]           # right, left wheel-centre speeds [m/s]: at rest
    [robot]                             # workbench.robot.RobotParams
    [limits]
    saturation = true                   # Eq. 9
    acceleration = true                 # Eq. 10
    [metrics]
    settling_band = 0.05                # [m]
    [disturbance]                       # optional: workbench.disturbance.Disturbance
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import AfterValidator, Field, model_validator

from workbench.disturbance import Disturbance
from workbench.errors import InputError, Problem
from workbench.files import Definition, load, one_of, sha256_file
from workbench.kinematics import INTEGRATORS
from workbench.robot import RobotParams
from workbench.trajectory import CsvTrajectory, Reference, TrajectoryDef, sample


class Simulation(Definition):
    """Sampling and integration."""

    ts: float = Field(0.1, gt=0, description="sample time Ts (the paper's S_s) [s]")
    duration: float = Field(30.0, gt=0, description="run length [s]")
    integrator: Annotated[str, AfterValidator(one_of("integrator", INTEGRATORS))] = Field(
        "arc", description="arc (exact), euler or rk4")


class Initial(Definition):
    """Initial state: pose and wheel speeds (at rest unless given)."""

    pose: Annotated[list[float], Field(min_length=3, max_length=3, description="x [m], y [m], theta [rad]")]
    wheel_speeds: Annotated[list[float], Field(min_length=2, max_length=2)] = [0.0, 0.0]


class Limits(Definition):
    """Which actuator limits apply (both, by default, for every controller)."""

    saturation: bool = Field(True, description="Eq. 9 speed saturation")
    acceleration: bool = Field(True, description="Eq. 10 wheel acceleration limit")


class MetricSettings(Definition):
    """Settings of the run metrics (workbench.metrics)."""

    settling_band: float = Field(0.05, gt=0, description="position-error band for settling time [m]")


#: Longest run, in samples (a 1e9 s duration would otherwise ask for terabytes).
MAX_STEPS = 2_000_000


class Scenario(Definition):
    """A validated scenario; ``source`` is the file it came from."""

    name: str = ""
    description: str = ""
    notes: str = ""
    trajectory: TrajectoryDef
    simulation: Simulation = Simulation()
    initial: Initial
    robot: RobotParams = RobotParams()
    limits: Limits = Limits()
    metrics: MetricSettings = MetricSettings()
    disturbance: Disturbance | None = None

    @model_validator(mode="after")
    def _length(self) -> "Scenario":
        n = self.simulation.duration / self.simulation.ts
        if n > MAX_STEPS:
            raise ValueError(f"simulation: duration/ts = {n:.4g} samples, more than the {MAX_STEPS:,} a run may have")
        return self

    @property
    def n_steps(self) -> int:
        """Number of samples k = 0 … round(duration/ts), inclusive."""
        return int(round(self.simulation.duration / self.simulation.ts)) + 1

    def reference(self) -> Reference:
        """The sampled reference for this scenario (with look-ahead samples)."""
        return sample(self.trajectory, self.simulation.ts, self.n_steps)


class LoadedScenario:
    """A scenario with where it came from: path, hash, and any bound data (CSV trajectory)."""

    def __init__(self, scenario: Scenario, path: Path | None, sha256: str):
        self.scenario = scenario
        self.path = path
        self.sha256 = sha256
        self._reference: Reference | None = None

    @property
    def name(self) -> str:
        return self.scenario.name

    def reference(self) -> Reference:
        """The scenario's sampled reference, computed once and shared by every controller and
        run of this scenario (a Reference is immutable)."""
        if self._reference is None:
            self._reference = self.scenario.reference()
        return self._reference


def load_scenario(path: str | Path) -> LoadedScenario:
    """Load, validate and bind a scenario file; all problems are reported together."""
    path = Path(path)
    sc = load(Scenario, path)
    if not sc.name:
        sc = sc.model_copy(update={"name": path.stem})
    if isinstance(sc.trajectory, CsvTrajectory):
        traj = sc.trajectory.bind(path.parent, str(path))
        if sc.simulation.duration > traj.span + 1e-9:
            raise InputError(Problem(str(path), "simulation.duration",
                                     f"{sc.simulation.duration} s is longer than the CSV trajectory ({traj.span:g} s)"))
        sc = sc.model_copy(update={"trajectory": traj})
    if sc.n_steps < 2:
        raise InputError(Problem(str(path), "simulation.duration", "shorter than one sample time"))
    return LoadedScenario(sc, path, sha256_file(path))
