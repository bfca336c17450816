"""Kanayama and Samson laws: exact tracking from the reference, convergence from an offset, analytic cases."""

import math

import numpy as np
import pytest

from tests.conftest import write_scenario
from workbench.controllers import ControllerContext, build
from workbench.errors import InputError
from workbench.robot import Pose
from workbench.scenario import load_scenario
from workbench.simulate import simulate
from workbench.trajectory import RefPoint

D = 1 / 13

LINE = """
[trajectory]
name = "line"
start = [0.0, 0.0]
heading = 0.5
speed = 0.2
[simulation]
ts = 0.1
duration = 20.0
[initial]
pose = {pose}
wheel_speeds = {wheels}
"""

CIRCLE = """
[trajectory]
name = "circle"
center = [0.0, 0.0]
radius = 0.5
speed = 0.2
[simulation]
ts = 0.1
duration = 20.0
[initial]
pose = {pose}
wheel_speeds = {wheels}
"""


def _run(tmp_path, text, controller):
    loaded = load_scenario(write_scenario(tmp_path, text))
    sc = loaded.scenario
    ref = sc.reference()
    return simulate(loaded, build(controller, ControllerContext(sc.robot, sc.simulation.ts, ref)), ref)


@pytest.mark.parametrize("controller", ["kanayama", "samson"])
def test_started_on_a_line_the_robot_drives_the_analytic_line(tmp_path, controller):
    r = _run(tmp_path, LINE.format(pose="[0.0, 0.0, 0.5]", wheels="[0.2, 0.2]"), controller)
    t = r.columns["t"]
    assert r.columns["x"] == pytest.approx(0.2 * math.cos(0.5) * t, abs=1e-12)
    assert r.columns["y"] == pytest.approx(0.2 * math.sin(0.5) * t, abs=1e-12)
    assert r.metrics["max_error"] < 1e-12


@pytest.mark.parametrize("controller", ["kanayama", "samson"])
def test_started_on_a_circle_the_robot_drives_the_analytic_circle(tmp_path, controller):
    """Radius 0.5 m at 0.2 m/s: ω = 0.4 rad/s; exact arcs keep the robot on x = r cos(ωt), y = r sin(ωt)."""
    sr, sl = 0.2 + 0.2 * D, 0.2 - 0.2 * D
    r = _run(tmp_path, CIRCLE.format(pose=f"[0.5, 0.0, {math.pi / 2}]", wheels=f"[{sr}, {sl}]"), controller)
    t = r.columns["t"]
    assert r.columns["x"] == pytest.approx(0.5 * np.cos(0.4 * t), abs=1e-11)
    assert r.columns["y"] == pytest.approx(0.5 * np.sin(0.4 * t), abs=1e-11)


@pytest.mark.parametrize("controller", ["kanayama", "samson"])
@pytest.mark.parametrize("text, pose", [(LINE, "[0.0, -0.3, 0.0]"), (CIRCLE, "[0.8, 0.0, 1.0]")])
def test_from_an_offset_the_robot_converges_to_the_reference(tmp_path, controller, text, pose):
    """Both starts are 0.3 m from the reference's start point, from rest. Linearised, the default
    gains decay e1 at K_x = 2 /s and e2, e3 as a critically damped pair at v_r·√K_y = 0.2·√50 ≈
    1.41 /s (K_θ = 2√K_y), so by t = 18 s the error is ~0.3·(1 + 1.41·18)·e^(−1.41·18) ≈ 7e-11 m
    (Samson's gains are faster still). The bound 1e-6 m allows 1e4 for the nonlinear approach and
    the acceleration limit; measured at most 4e-10 m."""
    r = _run(tmp_path, text.format(pose=pose, wheels="[0.0, 0.0]"), controller)
    e = r.columns["range_error"]
    assert e[0] == pytest.approx(0.3, abs=1e-12) and e[-20:].max() < 1e-6


def test_kanayama_law_hand_calculation():
    """e = (0.1, 0.2, 0.3) with v_r = 0.2, ω_r = 0.1, K = (2, 50, 14): the law's two lines by hand."""
    ctl = build("kanayama", ControllerContext(None, 0.1, None, {"kx": 2.0, "ky": 50.0, "ktheta": 14.0}))  # type: ignore[arg-type]
    v, w = ctl.step(0.0, Pose(0.0, 0.0, 0.0), RefPoint(0, 0.0, 0.1, 0.2, 0.3, 0.2, 0.1))
    assert v == pytest.approx(0.2 * math.cos(0.3) + 2.0 * 0.1)
    assert w == pytest.approx(0.1 + 0.2 * (50.0 * 0.2 + 14.0 * math.sin(0.3)))


def test_unknown_gain_is_a_located_error_with_a_suggestion():
    with pytest.raises(InputError, match="kxx: unknown key 'kxx' \\(did you mean 'kx'\\?\\)"):
        build("kanayama", ControllerContext(None, 0.1, None, {"kxx": 1.0}))  # type: ignore[arg-type]


def test_kanayama_damps_with_the_speed_magnitude_when_reversing():
    """v_r < 0: default uses |v_r| K_θ sin e3 (stable); signed_damping gives the literal law."""
    ref = RefPoint(0, 0.0, 0.0, 0.1, 0.3, -0.2, 0.0)
    pose = Pose(0.0, 0.0, 0.0)
    gains = {"kx": 2.0, "ky": 50.0, "ktheta": 14.0}
    _, w = build("kanayama", ControllerContext(None, 0.1, None, gains)).step(0.0, pose, ref)  # type: ignore[arg-type]
    _, w_lit = build("kanayama", ControllerContext(None, 0.1, None, {**gains, "signed_damping": True})).step(0.0, pose, ref)  # type: ignore[arg-type]
    e2, e3 = 0.1, 0.3
    assert w == pytest.approx(-0.2 * 50.0 * e2 + 0.2 * 14.0 * math.sin(e3))
    assert w_lit == pytest.approx(-0.2 * (50.0 * e2 + 14.0 * math.sin(e3)))


def test_literal_kanayama_law_diverges_when_the_reference_reverses(tmp_path):
    """On the paper's back-and-forth parabola the literal law loses the track; the default does not.

    Measured: total error 10.7 m (default) against 50.3 m (literal), whose error after the first
    cusp never comes back; a factor 2 states "loses the track" with room for retuned numerics."""
    from workbench.runner import run_scenario
    from tests.conftest import ROOT

    paper = ROOT / "scenarios" / "paper.toml"
    default, = run_scenario(paper, ["kanayama"])
    literal, = run_scenario(paper, ["kanayama"], {"kanayama": {"signed_damping": True}})
    assert default.metrics["total_error"] < 0.5 * literal.metrics["total_error"]
