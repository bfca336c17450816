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
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import AfterValidator, Field, field_validator

from workbench.bounds import ANGLE, POSITION, positive
from workbench.disturbance import Disturbance
from workbench.errors import InputError, Problem
from workbench.files import Definition, Name, checked, known, one_of, parse_toml, read_user_file, sha256_text, validate_parts
from workbench.kinematics import INTEGRATORS
from workbench.robot import RobotParams
from workbench.trajectory import CsvTrajectory, Reference, TrajectoryDef, sample


class Simulation(Definition):
    """Sampling and integration."""

    ts: positive(1e-4, 10.0) = Field(0.1, description="sample time Ts (the paper's S_s) [s] (0.1 ms … 10 s)")  # type: ignore[valid-type]
    duration: float = Field(30.0, gt=0, description="run length [s] (at most MAX_STEPS samples)")
    integrator: Annotated[str, AfterValidator(one_of("integrator", INTEGRATORS))] = Field(
        "arc", description="arc (exact), euler or rk4")


class Initial(Definition):
    """Initial state: pose and wheel speeds (at rest unless given)."""

    pose: Annotated[list[float], Field(min_length=3, max_length=3, description="x [m], y [m], theta [rad]")]
    wheel_speeds: Annotated[list[float], Field(min_length=2, max_length=2)] = Field(
        [0.0, 0.0], description="right, left wheel-centre speeds [m/s], within the robot's S_max")

    @field_validator("pose")
    @classmethod
    def _bounded(cls, pose: list[float]) -> list[float]:
        bad = [f"pose[{i}] = {v:g}" for i, (v, bound) in enumerate(zip(pose, (POSITION, POSITION, ANGLE))) if abs(v) > bound]
        if bad:
            raise ValueError(f"{' and '.join(bad)} beyond the bounds ±{POSITION:g} m, ±{POSITION:g} m, ±{ANGLE:g} rad")
        return pose


class Limits(Definition):
    """Which actuator limits apply (both, by default, for every controller)."""

    saturation: bool = Field(True, description="Eq. 9 speed saturation")
    acceleration: bool = Field(True, description="Eq. 10 wheel acceleration limit")


class MetricSettings(Definition):
    """Settings of the run metrics (workbench.metrics)."""

    settling_band: float = Field(0.05, ge=1e-6, le=1e3, description="position-error band for settling time [m]")


#: Longest run, in samples (a 1e9 s duration would otherwise ask for terabytes).
MAX_STEPS = 2_000_000


class Scenario(Definition):
    """A validated scenario; ``source`` is the file it came from."""

    file_kind: ClassVar[str] = "scenario"

    name: Name = ""
    description: str = ""
    notes: str = ""
    trajectory: TrajectoryDef
    simulation: Simulation = Simulation()
    initial: Initial
    robot: RobotParams = RobotParams()
    limits: Limits = Limits()
    metrics: MetricSettings = MetricSettings()
    disturbance: Disturbance | None = None

    @classmethod
    def checks(cls, parts: dict[str, Any], source: str, context: dict[str, Any]) -> list[Problem]:
        """Run length; initial wheel speeds within the robot's S_max."""
        out = []
        sim, initial, robot = parts.get("simulation"), parts.get("initial"), parts.get("robot")
        if known(sim, "ts", "duration"):
            n = sim.duration / sim.ts
            if n > MAX_STEPS:
                out.append(Problem(source, "simulation.duration", f"duration/ts = {n:.4g} samples, more than the "
                                                                  f"{MAX_STEPS:,} a run may have"))
        if known(initial, "wheel_speeds") and known(robot, "wheel_radius", "max_wheel_speed"):
            for i, (side, s) in enumerate(zip(("right", "left"), initial.wheel_speeds)):
                if abs(s) > robot.s_max * (1 + 1e-9):
                    out.append(Problem(source, f"initial.wheel_speeds[{i}]", f"{side} wheel-centre speed {s:g} m/s is beyond "
                                       f"this robot's S_max = ϖ_max·κ = {robot.s_max:g} m/s (Eq. 7)"))
        return out

    @property
    def n_steps(self) -> int:
        """Number of samples k = 0 … round(duration/ts), inclusive."""
        return int(round(self.simulation.duration / self.simulation.ts)) + 1

    def reference(self) -> Reference:
        """The sampled reference for this scenario (with look-ahead samples)."""
        return sample(self.trajectory, self.simulation.ts, self.n_steps)


class LoadedScenario:
    """A scenario with where it came from: path, hash, any bound data (CSV trajectory) and the
    warnings its checks found (a reference beyond the robot's limits)."""

    def __init__(self, scenario: Scenario, path: Path | None, sha256: str, warnings: list[Problem] | None = None):
        self.scenario = scenario
        self.path = path
        self.sha256 = sha256
        self.warnings: list[Problem] = list(warnings or [])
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


def reference_problems(sc: Scenario, ref: Reference, source: str) -> list[Problem]:
    """Whether the robot can follow the sampled reference: an error if it is not finite, a warning
    where it asks for more than the robot's limits (wheel-centre speeds S_R,L = S_r ± Ω_r·D/2 of
    Eq. 5 beyond S_max, Ω_r beyond Ω_max, wheel accelerations beyond β_max)."""
    n = sc.n_steps
    arrays = (ref.x[:n], ref.y[:n], ref.theta[:n], ref.v[:n], ref.omega[:n])
    if not all(np.isfinite(a).all() for a in arrays):
        return [Problem(source, "trajectory", "the sampled reference is not finite: choose smaller values")]
    rb = sc.robot
    v, w = ref.v[:n], ref.omega[:n]
    out = []
    checks = [("wheel-centre speed", np.abs(v) + 0.5 * rb.axle_length * np.abs(w), rb.s_max, "m/s", "S_max"),
              ("turn rate |Ω_r|", np.abs(w), rb.omega_max, "rad/s", "Ω_max")]
    if n > 1:
        acc = np.max(np.abs(np.diff(np.c_[v + 0.5 * rb.axle_length * w, v - 0.5 * rb.axle_length * w], axis=0)), axis=1)
        checks.append(("wheel-centre acceleration", np.r_[acc, 0.0] / sc.simulation.ts, rb.max_wheel_acceleration, "m/s²", "β_max"))
    for what, values, limit, unit, symbol in checks:
        k = int(np.argmax(values))
        if values[k] > limit * (1 + 1e-6):
            share = float(np.mean(values > limit * (1 + 1e-6)))
            out.append(Problem(source, "trajectory", f"the reference needs a {what} of {values[k]:.4g} {unit} at "
                               f"t = {ref.t[k]:g} s, beyond this robot's {symbol} = {limit:.4g} {unit} ({share:.0%} of "
                               "the run): no controller can follow it there", "warning"))
    return out


def load_scenario(path: str | Path) -> LoadedScenario:
    """Load, validate and bind a scenario file; all problems are reported together."""
    path = Path(path)
    source = str(path)
    raw = read_user_file(path, "scenario")
    obj, parts, problems = validate_parts(Scenario, parse_toml(raw, source), source)
    problems += checked(Scenario, parts, problems, source)
    traj = parts.get("trajectory")
    if isinstance(traj, CsvTrajectory) and not any(p.location.startswith("trajectory") for p in problems):
        try:
            traj = traj.bind(path.parent, source)
            sim = parts.get("simulation")
            if known(sim, "duration") and sim.duration > traj.span + 1e-9:
                problems.append(Problem(source, "simulation.duration", f"{sim.duration} s is longer than the CSV "
                                                                       f"trajectory ({traj.span:g} s)"))
        except InputError as exc:
            problems += exc.problems
    errors = [p for p in problems if p.severity == "error"]
    if errors or obj is None:
        raise InputError(errors or problems)
    sc = obj.model_copy(update={"name": obj.name or path.stem, "trajectory": traj})
    if sc.n_steps < 2:
        raise InputError(Problem(source, "simulation.duration", "shorter than one sample time"))
    ref = sc.reference()
    found = reference_problems(sc, ref, source)
    if any(p.severity == "error" for p in found):
        raise InputError([p for p in found if p.severity == "error"])
    loaded = LoadedScenario(sc, path, sha256_text(raw), found)
    loaded._reference = ref
    return loaded
