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


def _factors(d: DisturbanceRun, n: int, axle: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Each wheel's speed factor per sample, read through the public wheels(): a unit speed on one
    wheel and none on the other gives v = factor/2 (Eq. 5 inverted)."""
    right = np.array([2.0 * d.wheels(k, 1.0, 0.0, axle)[0] for k in range(n)])
    left = np.array([2.0 * d.wheels(k, 0.0, 1.0, axle)[0] for k in range(n)])
    return right, left


def test_slip_slows_each_wheel_by_a_uniform_fraction_up_to_slip():
    """slip = 0.2: each wheel keeps a fraction 1 − U·0.2, U ~ U[0, 1): never faster, never below 0.8,
    mean 0.9. With 20 000 draws the mean's σ is 0.2/√12/√20000 = 4.1e-4 (bound 0.002, about 5σ);
    the chance that no draw comes within 1e-3 of either end is (1 − 0.005)^20000 ≈ e^-100."""
    n = 20_000
    right, left = _factors(DisturbanceRun(Disturbance(slip=0.2, seed=1), n), n)
    for f in (right, left):
        assert f.max() <= 1.0 and f.min() >= 0.8
        assert abs(f.mean() - 0.9) < 0.002
        assert f.min() < 0.801 and f.max() > 0.999
    assert abs(np.corrcoef(right, left)[0, 1]) < 0.035       # the wheels slip independently (5σ of r)


def test_gain_and_slip_multiply():
    """gain (0.5, 1.0) with slip 0.2: the right wheel keeps 0.5·(1 − U·0.2) ∈ [0.4, 0.5], the left [0.8, 1]."""
    n = 5_000
    right, left = _factors(DisturbanceRun(Disturbance(wheel_gain=[0.5, 1.0], slip=0.2, seed=2), n), n)
    assert 0.4 <= right.min() and right.max() <= 0.5 and abs(right.mean() - 0.45) < 0.002
    assert 0.8 <= left.min() and left.max() <= 1.0 and abs(left.mean() - 0.9) < 0.004


class _Constant:
    """Commands (0.2 m/s, 0) at every step, whatever the pose."""

    name, params, diagnostic_names, diagnostics = "constant", {}, (), {}

    def reset(self):
        pass

    def step(self, t, state, reference):
        return 0.2, 0.0


def _open_loop(dist):
    """The constant command from (0, 0, 0) with the limits off, so the wheels get 0.2 m/s each."""
    loaded = load_scenario(ROOT / "scenarios" / "paper.toml")
    data = {**loaded.scenario.model_dump(), "limits": {"saturation": False, "acceleration": False},
            "initial": {"pose": [0.0, 0.0, 0.0], "wheel_speeds": [0.2, 0.2]}, "disturbance": dist}
    sc = validate(Scenario, data, "test")
    return simulate(LoadedScenario(sc, loaded.path, loaded.sha256), _Constant())


def test_a_smaller_right_wheel_drives_the_robot_on_a_right_hand_arc():
    """gain (0.95, 1.0): the wheels give v = (0.19 + 0.2)/2 = 0.195 m/s and ω = (0.19 − 0.2)/D
    = −0.13 rad/s (D = 1/13 m): a clockwise circle of radius |v/ω| = 1.5 m, exact under the arc
    integrator: x = (v/ω) sin(ωt), y = (v/ω)(1 − cos ωt), θ = ωt with v/ω = −1.5 m."""
    c = _open_loop({"wheel_gain": [0.95, 1.0]}).columns
    v, w = 0.195, -0.01 * 13.0
    t = c["t"]
    assert c["theta"] == pytest.approx(w * t, abs=1e-12)
    assert c["x"] == pytest.approx(v / w * np.sin(w * t), abs=1e-12)
    assert c["y"] == pytest.approx(v / w * (1.0 - np.cos(w * t)), abs=1e-12)
    assert (c["y"][1:] < 0).all()                            # to the right of the heading


def test_slip_shortens_every_step_by_at_most_slip():
    """slip = 0.2 at 0.2 m/s: the body speed (f_R + f_L)/2·0.2 lies in [0.16, 0.2] m/s, so each
    sample's chord is at most 0.02 m and at least 0.016·(chord/arc) m; on average 0.9·0.02 m.
    The turn per sample is |f_R − f_L|·0.2/D·Ts ≤ 0.2·0.2·13·0.1 = 0.052 rad, so chord/arc ≥
    sinc(0.026) > 0.9998. Mean over 300 steps: σ = 0.02·0.2/√24/√300 ≈ 5e-5 m (bound 3e-4)."""
    c = _open_loop({"slip": 0.2, "seed": 5}).columns
    chord = np.hypot(np.diff(c["x"]), np.diff(c["y"]))
    assert chord.max() <= 0.02 + 1e-15 and chord.min() >= 0.016 * 0.9998
    assert abs(chord.mean() - 0.018) < 3e-4
    assert np.abs(np.diff(c["theta"])).max() <= 0.052 + 1e-12


class _Recorder(_Constant):
    """The constant command, remembering the pose it was shown at each step."""

    def __init__(self):
        self.seen = []

    def step(self, t, state, reference):
        self.seen.append((state.x, state.y, state.theta))
        return 0.2, 0.0


def test_the_controller_sees_the_noisy_pose_and_the_record_keeps_the_true_one():
    """σ = (0.01 m, 0.02 m, 0.05 rad): seen − recorded is the noise. Over 301 samples its sample std
    lies within ±25 % of σ (the std's relative σ is 1/√(2·300) ≈ 4 %: about 6σ) and its mean within
    4σ/√301 of 0."""
    ctl = _Recorder()
    loaded = load_scenario(ROOT / "scenarios" / "paper.toml")
    data = {**loaded.scenario.model_dump(), "disturbance": {"pose_noise": [0.01, 0.02, 0.05], "seed": 7}}
    c = simulate(LoadedScenario(validate(Scenario, data, "test"), loaded.path, loaded.sha256), ctl).columns
    noise = np.array(ctl.seen) - np.column_stack([c["x"], c["y"], c["theta"]])
    for j, sigma in enumerate((0.01, 0.02, 0.05)):
        assert abs(noise[:, j].std() / sigma - 1.0) < 0.25
        assert abs(noise[:, j].mean()) < 4 * sigma / np.sqrt(len(noise))


def test_a_delayed_command_is_applied_k_samples_late():
    """delay = 3 with the limits off: the applied command is (0, 0) for 3 samples, then the commanded one."""
    c = _open_loop({"delay": 3}).columns
    assert (c["v"][:3] == 0).all() and (c["v"][3:] == c["v_cmd"][:-3]).all() and (c["v_cmd"] == 0.2).all()
