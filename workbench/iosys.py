"""python-control systems of the robot, of any controller and of the closed loop (discrete, dt = Ts).

The blocks are ``control.NonlinearIOSystem`` objects with named signals, so
``control.input_output_response`` simulates them and ``control.interconnect`` joins them to a
user's own blocks (a filter, an observer, a disturbance model):

- :func:`robot_system`: the differential-drive robot with the actuator limits applied exactly as
  in :func:`workbench.simulate.simulate` (Eq. 9 saturation, Eq. 10 wheel acceleration limit, then
  the scenario's integrator of Eq. 6). States ``x, y, theta`` [m, m, rad] and the wheel-centre
  speeds ``s_right, s_left`` [m/s] of the last sample (Eq. 10 needs them); inputs ``v_cmd,
  omega_cmd`` [m/s, rad/s]; outputs the pose and the applied ``v, omega``.
- :func:`controller_system`: a built controller as a block from pose ``x, y, theta`` to
  ``v_cmd, omega_cmd``. Its output is a pure function of (t, its memory, the pose): python-control
  evaluates output functions several times per sample, so a controller that remembers something
  between samples (the fuzzy law's held outputs) keeps that memory in the block's states through
  ``memory_names`` / ``memory()`` / ``set_memory()``. Stateless laws (Kanayama, Samson, MPC, LQR)
  have no states. The reference sample is k = round((t − t₀)/Ts).
- :func:`closed_loop_system`: both, joined by signal name, with external inputs ``dv, domega``
  added to the command before the limits (zero reproduces :func:`~workbench.simulate.simulate`).

``closed_loop_response`` runs it over a scenario and returns what ``simulate`` records; the tests
prove poses and commands equal to ``simulate`` to 1e-9. Disturbances of a scenario (noise,
delay, slip, gain errors) are not modelled here: a scenario with an active ``[disturbance]`` is
refused.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from workbench.controllers import Controller
from workbench.errors import InputError, Problem
from workbench.kinematics import INTEGRATORS
from workbench.limits import apply_limits
from workbench.robot import Pose
from workbench.scenario import LoadedScenario, Scenario
from workbench.trajectory import Reference

ROBOT_STATES = ("x", "y", "theta", "s_right", "s_left")
POSE = ("x", "y", "theta")
COMMAND = ("v_cmd", "omega_cmd")


def _scenario(scenario: Scenario | LoadedScenario) -> Scenario:
    sc = scenario.scenario if isinstance(scenario, LoadedScenario) else scenario
    if sc.disturbance is not None and sc.disturbance.is_active():
        raise InputError(Problem(sc.name or "scenario", "disturbance",
                                 "python-control systems model the undisturbed robot; remove the [disturbance] table"))
    return sc


def robot_system(scenario: Scenario | LoadedScenario, name: str = "robot") -> control.NonlinearIOSystem:
    """The robot with its actuator limits and integrator as a discrete ``NonlinearIOSystem``.

    Parameters
    ----------
    scenario : Scenario or LoadedScenario
        Supplies Ts [s], the robot and its limits, the integrator.
    name : str
        The system's name in an interconnection.

    Returns
    -------
    control.NonlinearIOSystem
        States (x, y, θ, s_right, s_left), inputs (v_cmd, ω_cmd), outputs (x, y, θ, v, ω).

    Examples
    --------
    >>> from workbench.scenario import load_scenario
    >>> sys = robot_system(load_scenario("scenarios/paper.toml"))
    >>> sys.dt, sys.state_labels, sys.input_labels
    (0.1, ['x', 'y', 'theta', 's_right', 's_left'], ['v_cmd', 'omega_cmd'])
    """
    sc = _scenario(scenario)
    ts, rb = sc.simulation.ts, sc.robot
    advance = INTEGRATORS[sc.simulation.integrator]
    s_max, w_max, dmax, axle = rb.s_max, rb.omega_max, rb.max_wheel_acceleration * ts, rb.axle_length
    use_sat, use_acc = sc.limits.saturation, sc.limits.acceleration

    def limited(x: np.ndarray, u: np.ndarray) -> Any:
        return apply_limits(float(u[0]), float(u[1]), float(x[3]), float(x[4]), s_max, w_max, dmax, axle,
                            use_saturation=use_sat, use_acceleration=use_acc)

    def update(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        lim = limited(x, u)
        px, py, pth = advance(float(x[0]), float(x[1]), float(x[2]), lim.v, lim.omega, ts)
        return np.array((px, py, pth, lim.s_right, lim.s_left))

    def output(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        lim = limited(x, u)
        return np.array((x[0], x[1], x[2], lim.v, lim.omega))

    return control.nlsys(update, output, inputs=list(COMMAND), outputs=[*POSE, "v", "omega"],
                         states=list(ROBOT_STATES), dt=ts, name=name)


def memory_names(controller: Controller) -> tuple[str, ...]:
    """Names of what ``controller`` remembers between samples (empty for a stateless law).

    A controller declares it with ``memory_names`` and ``memory()``/``set_memory()``, or
    ``stateless = True``; one that does neither cannot become a block (its output would not be a
    function of the block's states).
    """
    names = getattr(controller, "memory_names", None)
    if names is not None:
        return tuple(names)
    if getattr(controller, "stateless", False):
        return ()
    raise InputError(Problem(f"controller '{controller.name}'", "memory_names",
                             "a controller block needs to know what the law remembers between samples: "
                             "declare stateless = True, or memory_names with memory() and set_memory()"))


def controller_system(controller: Controller, reference: Reference, name: str = "controller") -> control.NonlinearIOSystem:
    """A built controller as a discrete block from the measured pose to the command.

    Parameters
    ----------
    controller : Controller
        Built for a run (``workbench.controllers.build``), with ``reference``.
    reference : Reference
        The sampled reference it tracks; sample k is taken at t = t₀ + k·Ts.
    name : str
        The system's name in an interconnection.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs (x, y, θ), outputs (v_cmd, ω_cmd), states :func:`memory_names`.
    """
    memory = memory_names(controller)
    ts, t0, n = reference.ts, float(reference.t[0]), len(reference)

    def command(t: float, xc: np.ndarray, u: np.ndarray) -> tuple[float, float]:
        k = min(max(int(round((t - t0) / ts)), 0), n - 1)
        if memory:
            controller.set_memory(tuple(float(v) for v in xc))  # type: ignore[attr-defined]
        else:
            controller.reset()
        r = reference.point(k)
        return controller.step(r.t, Pose(float(u[0]), float(u[1]), float(u[2])), r)

    def output(t: float, xc: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        return np.array(command(t, xc, u))

    def update(t: float, xc: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        command(t, xc, u)
        return np.array(controller.memory(), dtype=float)  # type: ignore[attr-defined]

    return control.nlsys(update if memory else None, output, inputs=list(POSE), outputs=list(COMMAND),
                         states=list(memory) if memory else None, dt=ts, name=name)


def closed_loop_system(scenario: Scenario | LoadedScenario, controller: Controller,
                       reference: Reference | None = None) -> control.InterconnectedSystem:
    """Robot and controller joined by signal name; external inputs ``dv, domega`` add to the command.

    Outputs: x, y, θ [m, m, rad], v_cmd, ω_cmd (the controller's command), v, ω (applied after
    Eqs. 9–10) [m/s, rad/s]. States: the robot's, then the controller's memory.
    """
    if reference is None:
        if not isinstance(scenario, LoadedScenario):
            raise TypeError("pass the reference, or a LoadedScenario that has one")
        reference = scenario.reference()
    robot = robot_system(scenario)
    ctrl = controller_system(controller, reference)
    return control.interconnect(
        [robot, ctrl], name="closed_loop",
        connections=[["controller.x", "robot.x"], ["controller.y", "robot.y"], ["controller.theta", "robot.theta"],
                     ["robot.v_cmd", "controller.v_cmd"], ["robot.omega_cmd", "controller.omega_cmd"]],
        inplist=["robot.v_cmd", "robot.omega_cmd"], inputs=["dv", "domega"],
        outlist=["robot.x", "robot.y", "robot.theta", "controller.v_cmd", "controller.omega_cmd", "robot.v", "robot.omega"],
        outputs=[*POSE, *COMMAND, "v", "omega"])


def initial_state(scenario: Scenario | LoadedScenario, controller: Controller) -> np.ndarray:
    """The closed loop's state at k = 0: the scenario's pose and wheel speeds, the controller's
    memory after ``reset()``."""
    sc = _scenario(scenario)
    memory: tuple[float, ...] = ()
    if memory_names(controller):
        controller.reset()
        memory = tuple(controller.memory())  # type: ignore[attr-defined]
    else:
        controller.reset()
    return np.array((*sc.initial.pose, *sc.initial.wheel_speeds, *memory), dtype=float)


def closed_loop_response(loaded: LoadedScenario, controller: Controller) -> control.TimeResponseData:
    """``control.input_output_response`` of :func:`closed_loop_system` over the scenario's samples
    (t = k·Ts, k = 0 … n−1) with zero external input."""
    sc = _scenario(loaded)
    ref = loaded.reference()
    sys = closed_loop_system(loaded, controller, ref)
    t = ref.t[:sc.n_steps]
    return control.input_output_response(sys, t, np.zeros((2, len(t))), initial_state(loaded, controller))
