"""python-control systems: the closed loop's input_output_response equals simulate (1e-9) for the
paper's controllers, blocks interconnect with a user's own block, bad uses are refused."""

from __future__ import annotations

import control
import numpy as np
import pytest

from workbench.controllers import ControllerContext, build
from workbench.errors import InputError
from workbench.iosys import closed_loop_response, closed_loop_system, controller_system, initial_state, robot_system
from workbench.scenario import load_scenario
from workbench.simulate import simulate


def _built(loaded, name, options=None):
    return build(name, ControllerContext.for_scenario(loaded.scenario, loaded.reference(), options or {}))


@pytest.mark.parametrize("scenario", ["scenarios/paper.toml", "scenarios/figure8.toml"])
@pytest.mark.parametrize("name", ["kanayama", "samson", "fuzzy", "mpc", "lqr"])
def test_input_output_response_of_the_closed_loop_equals_simulate(scenario, name):
    loaded = load_scenario(scenario)
    ref = simulate(loaded, _built(loaded, name)).columns
    resp = closed_loop_response(loaded, _built(loaded, name))
    y = dict(zip(resp.output_labels, resp.outputs))
    for ours, theirs in [("x", "x"), ("y", "y"), ("theta", "theta"), ("v_cmd", "v_cmd"),
                         ("omega_cmd", "omega_cmd"), ("v", "v"), ("omega", "omega")]:
        np.testing.assert_allclose(y[ours], ref[theirs], rtol=0, atol=1e-9, err_msg=f"{name}: {ours}")
    assert ref["saturated"].any() or ref["accel_limited"].any()   # the limits were exercised


def test_a_users_block_interconnects_with_the_robot():
    # A user's proportional heading controller, written with python-control only, drives our robot.
    loaded = load_scenario("scenarios/figure8.toml")
    robot = robot_system(loaded)
    user = control.nlsys(None, lambda t, x, u, p: np.array([0.1, -2.0 * u[2]]), inputs=["x", "y", "theta"],
                         outputs=["v_cmd", "omega_cmd"], dt=robot.dt, name="user")
    loop = control.interconnect([user, robot], inplist=[], outlist=["robot.theta", "robot.v", "robot.x", "robot.y", "robot.omega"],
                                outputs=["theta", "v", "x", "y", "omega"])
    t = np.arange(50) * robot.dt
    resp = control.input_output_response(loop, t, np.zeros((0, 50)), [0.0, 0.0, 1.0, 0.0, 0.0])
    theta = resp.outputs[0]
    assert abs(theta[-1]) < 0.1 * abs(theta[0])          # the heading loop θ ← θ(1 − 2Ts) decays
    np.testing.assert_allclose(theta[1], 1.0 - 2.0 * robot.dt * 1.0, atol=1e-12)   # one step by hand (no limit active)
    assert resp.outputs[1][1] == pytest.approx(0.1)


def test_external_command_input_adds_to_the_controller_output():
    loaded = load_scenario("scenarios/figure8.toml")
    ctrl = _built(loaded, "kanayama")
    sys = closed_loop_system(loaded, ctrl)
    t = loaded.reference().t[:5]
    u = np.zeros((2, 5))
    u[0, 0] = 0.05                                       # push v by 5 cm/s at k = 0 only
    base = control.input_output_response(sys, t, np.zeros((2, 5)), initial_state(loaded, ctrl))
    push = control.input_output_response(sys, t, u, initial_state(loaded, ctrl))
    dv = push.outputs[list(push.output_labels).index("v")][0] - base.outputs[list(base.output_labels).index("v")][0]
    assert 0 < dv <= 0.05 + 1e-12                         # the push reached the wheels (less if a limit bit)


def test_a_controller_that_does_not_declare_its_memory_is_refused():
    class Opaque:
        name = "opaque"
        params: dict = {}
        diagnostic_names: tuple = ()
        diagnostics: dict = {}

        def reset(self): ...

        def step(self, t, state, reference):
            return 0.0, 0.0

    with pytest.raises(InputError, match="remembers between samples"):
        controller_system(Opaque(), load_scenario("scenarios/paper.toml").reference())


def test_a_disturbed_scenario_is_refused(tmp_path):
    path = tmp_path / "noisy.toml"
    path.write_text('[trajectory]\nname = "line"\nspeed = 0.2\n[simulation]\nts = 0.1\nduration = 2.0\n'
                    '[initial]\npose = [0.0, 0.1, 0.0]\n[disturbance]\npose_noise = [0.01, 0.01, 0.01]\nseed = 1\n',
                    encoding="utf-8")
    with pytest.raises(InputError, match="undisturbed robot"):
        robot_system(load_scenario(path))
