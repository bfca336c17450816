"""Disturbances: off means bit-identical, each one changes the run as stated, seeded and recorded."""

import numpy as np
import pytest

from tests.conftest import ROOT
from workbench.controllers import ControllerContext, build
from workbench.disturbance import Disturbance, DisturbanceRun
from workbench.errors import InputError
from workbench.files import validate
from workbench.scenario import LoadedScenario, Scenario, load_scenario
from workbench.simulate import simulate


def _run(dist=None):
    loaded = load_scenario(ROOT / "scenarios" / "paper.toml")
    sc = loaded.scenario
    if dist is not None:
        sc = validate(Scenario, {**sc.model_dump(), "disturbance": dist}, "test")
    loaded = LoadedScenario(sc, loaded.path, loaded.sha256)
    ctl = build("kanayama", ControllerContext(sc.robot, sc.simulation.ts, sc.reference()))
    return simulate(loaded, ctl)


def test_inactive_disturbance_table_gives_the_same_trajectory_as_none():
    a, b = _run(), _run({})
    for name in ("x", "y", "theta", "v", "omega"):
        np.testing.assert_array_equal(a.columns[name], b.columns[name])
    assert a.run_id != b.run_id and b.meta["dist_seed"] == 0 and "dist_seed" not in a.meta


@pytest.mark.parametrize("dist", [{"pose_noise": [0.01, 0.01, 0.02]}, {"wheel_gain": [0.95, 1.0]},
                                  {"slip": 0.2}, {"delay": 2}])
def test_each_disturbance_changes_the_path_and_is_recorded(dist):
    a, b = _run(), _run(dist)
    assert not np.array_equal(a.columns["x"], b.columns["x"])
    key = {"pose_noise": "dist_noise_theta", "wheel_gain": "dist_gain_right", "slip": "dist_slip", "delay": "dist_delay"}
    assert b.meta[key[next(iter(dist))]] != Disturbance().meta()[key[next(iter(dist))]]


def test_same_seed_same_run_other_seed_other_run():
    d = {"pose_noise": [0.01, 0.01, 0.02], "slip": 0.1}
    a, b, c = _run({**d, "seed": 3}), _run({**d, "seed": 3}), _run({**d, "seed": 4})
    np.testing.assert_array_equal(a.columns["x"], b.columns["x"])
    assert not np.array_equal(a.columns["x"], c.columns["x"])


def test_delay_applies_zero_then_the_command_k_samples_late():
    d = DisturbanceRun(Disturbance(delay=2), 5)
    out = [d.delayed(k, float(k + 1), 0.0) for k in range(5)]
    assert out == [(0.0, 0.0), (0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]


def test_gain_error_scales_the_wheels():
    d = DisturbanceRun(Disturbance(wheel_gain=[0.5, 1.0]), 1)
    assert d.wheels(0, 0.2, 0.2, 0.1) == pytest.approx((0.15, -1.0))


def test_bad_settings_are_located():
    with pytest.raises(InputError, match="disturbance.slip"):
        validate(Scenario, {"trajectory": {"name": "line"}, "initial": {"pose": [0, 0, 0]},
                            "disturbance": {"slip": 1.5}}, "s.toml")
