"""The fuzzy controller in the simulation: tracks the paper scenario, applies the no-rule-fired
policy and records clipping per step, and both engines drive the robot the same way."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from workbench.controllers import ControllerContext, build
from workbench.errors import InputError, SimulationError
from workbench.robot import Pose
from workbench.scenario import load_scenario
from workbench.simulate import simulate
from workbench.trajectory import RefPoint

ROOT = Path(__file__).resolve().parents[1]
PAPER_RB = (ROOT / "rulebases" / "paper.toml").read_text()
HOLEY = PAPER_RB.replace('terms.VBF = { shape = "trapmf", params = [0.1, 0.2, 1.0, 1.0] }',
                         'terms.VBF = { shape = "trapmf", params = [0.9, 0.95, 1.0, 1.0] }')


def controller(options: dict, scenario: str = "paper.toml"):
    loaded = load_scenario(ROOT / "scenarios" / scenario)
    sc = loaded.scenario
    ref = sc.reference()
    return loaded, ref, build("fuzzy", ControllerContext(sc.robot, sc.simulation.ts, ref, options, "options"))


def point(x: float = 0.5, y: float = 0.0, v: float = 0.2, w: float = 0.1) -> RefPoint:
    return RefPoint(k=0, t=0.0, x=x, y=y, theta=0.0, v=v, omega=w)


@pytest.mark.parametrize("name", ["paper", "coupled", "correction"])
def test_shipped_rulebases_track_the_paper_scenario(name: str) -> None:
    """Tracking, against a reference that needs no controller: a robot that never moved from its
    start would accumulate Σ_k |p_r(k) − p0| ≈ 209 m over the run; each shipped rule base gets below
    a fifth of that (measured 16.4, 25.1, 32.1 m) and ends within a quarter of its 0.8 m start
    distance over the last 5 s (measured at most 0.09 m)."""
    loaded, ref, ctl = controller({"rulebase": str(ROOT / "rulebases" / f"{name}.toml")})
    r = simulate(loaded, ctl, ref)
    err = np.hypot(r.columns["x"] - r.columns["x_ref"], r.columns["y"] - r.columns["y_ref"])
    x0, y0, _ = loaded.scenario.initial.pose
    standing = np.hypot(r.columns["x_ref"] - x0, r.columns["y_ref"] - y0).sum()
    assert r.metrics["total_error"] < 0.2 * standing, (name, r.metrics["total_error"], standing)
    assert err[-50:].max() < 0.25 * err[0], (name, err[-50:].max())
    assert np.all(r.diagnostics["no_rule_fired"] == 0)


def test_both_engines_drive_the_robot_alike() -> None:
    loaded, ref, fast = controller({})
    _, _, sk = controller({"engine": "skfuzzy"})
    a, b = simulate(loaded, fast, ref), simulate(loaded, sk, ref)
    # Each evaluation agrees to the fast engine's table bound (test_fuzzy_engines) and the tracking
    # loop contracts (test_stability_run), so the runs' totals differ by the same order: measured
    # 5e-6 relative. 1e-3 keeps a margin of 200 and fails an engine that drives the robot elsewhere.
    assert abs(a.metrics["total_error"] - b.metrics["total_error"]) < 1e-3 * b.metrics["total_error"]
    assert a.meta["param_engine"] == "fast" and b.meta["param_engine"] == "skfuzzy"
    assert len(a.meta["rulebase_sha256"]) == 64


def test_default_rulebase_is_the_papers() -> None:
    _, _, ctl = controller({})
    assert ctl.params["rulebase"].endswith("paper.toml")


def test_hold_policy_keeps_the_previous_value_and_records_it(tmp_path: Path) -> None:
    rb = tmp_path / "holey.toml"
    rb.write_text(HOLEY)
    _, _, ctl = controller({"rulebase": str(rb), "no_rule_fired": "hold"})
    v1, _ = ctl.step(0.0, Pose(0.0, 0.0, 0.0), point(x=0.05))          # range 0.05 m: rules fire
    assert ctl.diagnostics["no_rule_fired"] == 0
    v2, _ = ctl.step(0.1, Pose(0.0, 0.0, 0.0), point(x=0.5))           # range 0.5 m: hole
    assert ctl.diagnostics["no_rule_fired"] == 1 and v2 == v1


def test_default_policy_uses_the_stated_default(tmp_path: Path) -> None:
    rb = tmp_path / "holey.toml"
    rb.write_text(HOLEY)
    _, _, ctl = controller({"rulebase": str(rb), "no_rule_fired": "default"})
    v, _ = ctl.step(0.0, Pose(0.0, 0.0, 0.0), point(x=0.5))
    assert v == 0.0 and ctl.diagnostics["no_rule_fired"] == 1


def test_error_policy_stops_the_run(tmp_path: Path) -> None:
    rb = tmp_path / "holey.toml"
    rb.write_text(HOLEY)
    _, _, ctl = controller({"rulebase": str(rb), "no_rule_fired": "error", "engine": "skfuzzy"})
    with pytest.raises(SimulationError, match="no fuzzy rule fired for output 'v'"):
        ctl.step(0.0, Pose(0.0, 0.0, 0.0), point(x=0.5))


def test_inputs_outside_the_universe_are_clipped_and_counted() -> None:
    _, _, ctl = controller({})
    far, _ = ctl.step(0.0, Pose(0.0, 0.0, 0.0), point(x=3.0))
    assert ctl.diagnostics["inputs_clipped"] == 1
    edge, _ = ctl.step(0.0, Pose(0.0, 0.0, 0.0), point(x=1.0))
    assert ctl.diagnostics["inputs_clipped"] == 0 and far == edge


def test_correction_mode_adds_to_the_feedforward() -> None:
    _, _, ctl = controller({"rulebase": str(ROOT / "rulebases" / "correction.toml")})
    v, w = ctl.step(0.0, Pose(0.0, 0.0, 0.0), point(x=0.0, v=0.2, w=0.7))   # zero error: corrections ~0
    assert math.isclose(v, 0.2, abs_tol=1e-3) and math.isclose(w, 0.7, abs_tol=1e-3)


def test_firing_diagnostics_name_the_strongest_rule() -> None:
    _, _, ctl = controller({"firing_diagnostics": True})
    ctl.step(0.0, Pose(0.0, 0.0, 0.0), point(x=0.05, y=0.0))
    assert ctl.diagnostics["top_rule_v"] == 5 and ctl.diagnostics["top_v"] == pytest.approx(1.0)
    assert ctl.diagnostics["top_rule_omega"] == 11


def test_unknown_option_is_a_located_error() -> None:
    with pytest.raises(InputError, match="options: polcy: unknown key 'polcy'"):
        controller({"polcy": "hold"})
