"""The tracking errors a run records (``steps.csv``'s e1, e2, e3, range_error, heading_error) are
Eqs. 11–14 of the recorded poses: checked row by row against the scalar tracking-error function,
in memory and after the CSV round trip, and against a start pose worked out by hand that needs
the heading error wrapped."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.conftest import ROOT, write_scenario
from workbench.controllers import ControllerContext, build
from workbench.results import load_steps, write_results
from workbench.scenario import LoadedScenario, Scenario, load_scenario
from workbench.simulate import simulate
from workbench.files import validate
from workbench.tracking import tracking_error

ERRORS = ("e1", "e2", "e3", "range_error", "heading_error")

# A straight reference along +x at 0.2 m/s; the robot starts 0.1 m to its right (y = -0.1) with
# a heading of 2π + 0.3 rad: the same direction as 0.3 rad, one full turn further on.
WRAP = """
[trajectory]
name = "line"
heading = 0.0
speed = 0.2
[simulation]
ts = 0.1
duration = 8.0
[initial]
pose = [0.0, -0.1, {theta0}]
"""


def _run(loaded: LoadedScenario, controller: str = "kanayama"):
    sc = loaded.scenario
    ref = sc.reference()
    return simulate(loaded, build(controller, ControllerContext(sc.robot, sc.simulation.ts, ref)), ref)


def _by_hand(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The scalar tracking error (Eqs. 11–14) at every recorded pose, one row at a time."""
    rows = [tracking_error(*(float(columns[k][i]) for k in ("x", "y", "theta", "x_ref", "y_ref", "theta_ref")))
            for i in range(len(columns["x"]))]
    return {name: np.array([getattr(r, name) for r in rows]) for name in ERRORS}


def _angle_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a − b| for angles, so −π and π (the same bearing) are 0 apart."""
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


@pytest.mark.parametrize("scenario, controller", [("paper.toml", "kanayama"), ("figure8.toml", "mpc"),
                                                  ("paper.toml", "fuzzy")])
def test_recorded_errors_are_the_tracking_error_of_the_recorded_poses(scenario, controller):
    """Every step of a whole run: the five recorded error columns equal tracking_error() there."""
    result = _run(load_scenario(ROOT / "scenarios" / scenario), controller)
    expected = _by_hand(result.columns)
    for name in ("e1", "e2", "e3", "range_error"):
        np.testing.assert_allclose(result.columns[name], expected[name], rtol=0, atol=1e-12, err_msg=name)
    assert _angle_gap(result.columns["heading_error"], expected["heading_error"]).max() < 1e-12
    assert np.abs(result.columns["e2"]).max() > 0.05          # the run has a cross-track error to get wrong


def test_recorded_errors_survive_the_csv_round_trip(tmp_path):
    """steps.csv holds the same errors: recomputed from its own poses they agree to the CSV's rounding.

    The CSV keeps 10 significant digits, so each coordinate (|x|, |y| < 2 m) moves by at most
    1e-9 m and e1, e2, ε_b by at most ~3e-9 m: 1e-8 m bounds them. The bearing ε_ϑ = atan2(e2, e1)
    moves by |δe| / ε_b, so its bound is 1e-8 / ε_b per row (plus the angles' own 1e-8)."""
    result = _run(load_scenario(ROOT / "scenarios" / "paper.toml"))
    write_results(tmp_path, [result])
    steps = load_steps(tmp_path)
    cols = {k: steps[k].to_numpy(float) for k in ("x", "y", "theta", "x_ref", "y_ref", "theta_ref", *ERRORS)}
    expected = _by_hand(cols)
    for name in ("e1", "e2", "e3", "range_error"):
        np.testing.assert_allclose(cols[name], expected[name], rtol=0, atol=1e-8, err_msg=name)
    bound = 1e-8 / np.maximum(cols["range_error"], 1e-12) + 1e-8
    assert (_angle_gap(cols["heading_error"], expected["heading_error"]) <= bound).all()


def test_start_pose_by_hand_needs_the_heading_error_wrapped(tmp_path):
    """Step 0 is the start pose, before any command: with (x, y, θ) = (0, −0.1, 2π + 0.3) and the
    reference at (0, 0, 0): dx = 0, dy = 0.1, so e1 = 0.1 sin 0.3, e2 = 0.1 cos 0.3 (the reference is
    ahead and to the left), e3 = wrap(0 − 2π − 0.3) = −0.3, ε_b = 0.1, ε_ϑ = π/2 − 0.3."""
    result = _run(load_scenario(write_scenario(tmp_path, WRAP.format(theta0=2 * math.pi + 0.3))))
    c = result.columns
    got = [c[name][0] for name in ERRORS]
    assert got == pytest.approx([0.1 * math.sin(0.3), 0.1 * math.cos(0.3), -0.3, 0.1, math.pi / 2 - 0.3], abs=1e-15)
    # θ keeps its extra turn for the whole run (θ is recorded continuous), e3 never does
    assert (c["theta"] - c["theta_ref"] > 1.5 * math.pi).all()
    assert (np.abs(c["e3"]) <= math.pi).all() and np.abs(c["e3"][-20:]).max() < 0.05


def test_the_same_start_one_turn_back_records_the_same_errors(tmp_path):
    """θ0 = 0.3 − 2π and θ0 = 0.3 are the same pose: every recorded error column is the same."""
    a = _run(load_scenario(write_scenario(tmp_path, WRAP.format(theta0=0.3 - 2 * math.pi), "a.toml")))
    b = _run(load_scenario(write_scenario(tmp_path, WRAP.format(theta0=0.3), "b.toml")))
    for name in ERRORS:
        np.testing.assert_allclose(a.columns[name], b.columns[name], rtol=0, atol=1e-9, err_msg=name)


def test_noisy_measurements_do_not_enter_the_recorded_errors():
    """With pose noise the controller sees a noisy pose, but the record holds the true pose and its
    true errors (disturbance.py)."""
    base = load_scenario(ROOT / "scenarios" / "paper.toml")
    sc = validate(Scenario, {**base.scenario.model_dump(), "disturbance": {"pose_noise": [0.02, 0.02, 0.05]}}, "t")
    result = _run(LoadedScenario(sc, base.path, base.sha256))
    expected = _by_hand(result.columns)
    for name in ("e1", "e2", "e3", "range_error"):
        np.testing.assert_allclose(result.columns[name], expected[name], rtol=0, atol=1e-12, err_msg=name)
