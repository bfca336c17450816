"""The simulation loop: recorded columns, limits from rest, timing, run ids, NaN handling."""

import math
import time

import numpy as np
import pytest

from tests.conftest import MINIMAL, ROOT, write_scenario
from workbench.controllers import ControllerContext, build
from workbench.errors import SimulationError
from workbench.results import STEP_COLUMNS
from workbench.scenario import load_scenario
from workbench.simulate import simulate


def _paper(controller="kanayama"):
    loaded = load_scenario(ROOT / "scenarios" / "paper.toml")
    sc = loaded.scenario
    ref = sc.reference()
    return loaded, build(controller, ControllerContext(sc.robot, sc.simulation.ts, ref)), ref


def test_paper_run_has_301_steps_and_every_column():
    loaded, ctl, ref = _paper()
    r = simulate(loaded, ctl, ref)
    assert r.n == 301
    df = r.to_pandas()
    assert list(df.columns[:len(STEP_COLUMNS)]) == list(STEP_COLUMNS)
    assert df["t"].iloc[-1] == pytest.approx(30.0)
    assert (df["compute_time_s"] > 0).all()


def test_commands_recorded_before_and_after_limits():
    """Applied commands respect Eq. 9 and Eq. 10 every step; commanded ones may not."""
    loaded, ctl, ref = _paper()
    c = simulate(loaded, ctl, ref).columns
    kappa, beta_ts = 0.02, 3.0 * 0.1
    s_r, s_l = c["wheel_speed_right"] * kappa, c["wheel_speed_left"] * kappa
    assert np.abs(np.diff(np.r_[0.0, s_r])).max() <= beta_ts + 1e-12
    assert np.abs(np.diff(np.r_[0.0, s_l])).max() <= beta_ts + 1e-12
    assert np.abs(c["v"]).max() <= 0.5 + 1e-12 and np.abs(c["omega"]).max() <= 13 + 1e-9
    assert c["limited"][0]                                        # from rest, Eq. 10 acts first
    assert np.any(np.abs(c["omega_cmd"] - c["omega"]) > 1e-3)     # the law asked for more than allowed


def test_first_samples_are_shaped_by_the_acceleration_limit():
    """From rest each wheel may reach at most k·β·Ts after k samples."""
    loaded, ctl, ref = _paper()
    c = simulate(loaded, ctl, ref).columns
    k = np.arange(1, 6)
    assert (np.abs(c["wheel_speed_right"][:5]) * 0.02 <= k * 0.3 + 1e-12).all()


def test_run_id_is_deterministic_and_depends_on_parameters(tmp_path):
    loaded, ctl, ref = _paper()
    a, b = simulate(loaded, ctl, ref), simulate(loaded, ctl, ref)
    assert a.run_id == b.run_id
    sc = loaded.scenario
    other = build("kanayama", ControllerContext(sc.robot, sc.simulation.ts, ref, {"kx": 1.0}))
    assert simulate(loaded, other, ref).run_id != a.run_id


class _NaN:
    name, params, diagnostic_names, diagnostics = "nan", {}, (), {}

    def reset(self):
        pass

    def step(self, t, state, reference):
        return (0.1, math.nan) if t > 0.2 else (0.1, 0.0)


def test_non_finite_command_stops_the_run_with_its_step(tmp_path):
    loaded = load_scenario(write_scenario(tmp_path, MINIMAL))
    with pytest.raises(SimulationError, match="step 3"):
        simulate(loaded, _NaN())


class _Scripted:
    """A controller with a fixed command, a diagnostic it reports only on even steps, and a
    minimum call time (sleep: a lower bound, never an upper one)."""

    name, params, diagnostic_names = "scripted", {"v": 2.0}, ("even", "never")

    def __init__(self, v=2.0, omega=0.0, sleep=0.0):
        self.v, self.omega, self.sleep, self.diagnostics = v, omega, sleep, {}
        self.k = 0

    def reset(self):
        self.k = 0

    def step(self, t, state, reference):
        if self.sleep:
            time.sleep(self.sleep)
        self.diagnostics = {"even": float(self.k)} if self.k % 2 == 0 else {}
        self.k += 1
        return self.v, self.omega


def _minimal(tmp_path, limits="", **initial):
    text = MINIMAL + (f"[limits]\n{limits}\n" if limits else "")
    return load_scenario(write_scenario(tmp_path, text))


def test_result_names_its_run_and_records_diagnostics_with_nan_where_none_was_reported(tmp_path):
    loaded = _minimal(tmp_path)
    r = simulate(loaded, _Scripted(v=0.1))
    assert (r.controller, r.scenario, r.ts, r.n) == ("scripted", loaded.scenario.name, 0.1, 31)
    even = r.diagnostics["even"]
    assert even.dtype == np.float64 and even[0::2].tolist() == [float(k) for k in range(0, 31, 2)]
    assert np.isnan(even[1::2]).all() and np.isnan(r.diagnostics["never"]).all()
    fine = simulate(load_scenario(write_scenario(tmp_path, MINIMAL.replace("ts = 0.1", "ts = 0.05"), "fine.toml")),
                    _Scripted(v=0.1))
    assert (fine.ts, fine.n) == (0.05, 61)


def test_with_both_limits_off_the_command_is_applied_as_given(tmp_path):
    """2 m/s from rest: four times S_max and far above β·Ts per sample, applied unchanged."""
    r = simulate(_minimal(tmp_path, "saturation = false\nacceleration = false"), _Scripted(v=2.0, omega=20.0))
    c = r.columns
    assert (c["v"] == 2.0).all() and (c["omega"] == 20.0).all() and not c["limited"].any()
    only_eq10 = simulate(_minimal(tmp_path, "saturation = false"), _Scripted(v=2.0)).columns
    assert only_eq10["v"][0] == pytest.approx(0.3) and not only_eq10["saturated"].any()
    only_eq9 = simulate(_minimal(tmp_path, "acceleration = false"), _Scripted(v=2.0)).columns
    assert (only_eq9["v"] == 0.5).all() and not only_eq9["accel_limited"].any()


def test_wheel_speed_columns_are_the_applied_command_through_eq5(tmp_path):
    """Ω_R·κ, Ω_L·κ are the wheel-centre speeds: (S_R + S_L)/2 = v and (S_R − S_L)/D = ω (Eq. 5)."""
    loaded, ctl, ref = _paper()
    c = simulate(loaded, ctl, ref).columns
    rb = loaded.scenario.robot
    s_r, s_l = c["wheel_speed_right"] * rb.wheel_radius, c["wheel_speed_left"] * rb.wheel_radius
    assert 0.5 * (s_r + s_l) == pytest.approx(c["v"], abs=1e-12)
    assert (s_r - s_l) / rb.axle_length == pytest.approx(c["omega"], abs=1e-9)


def test_compute_time_is_the_controller_call_in_seconds():
    """A controller that sleeps 2 ms per call: each recorded time is at least that, and all of them
    together fit inside the wall time of the whole run (both facts, not speeds)."""
    loaded = load_scenario(ROOT / "scenarios" / "paper.toml")
    sc = loaded.scenario.model_copy(update={"simulation": loaded.scenario.simulation.model_copy(update={"duration": 1.0})})
    t0 = time.perf_counter()
    r = simulate(type(loaded)(sc, loaded.path, loaded.sha256), _Scripted(v=0.1, sleep=0.002))
    wall = time.perf_counter() - t0
    ct = r.columns["compute_time_s"]
    assert (ct >= 0.002).all() and ct.sum() <= wall


def test_a_given_reference_is_the_one_used(tmp_path):
    """simulate(loaded, controller, reference) runs on that reference, not the scenario's own."""
    loaded = _minimal(tmp_path)
    own = loaded.reference()
    shifted = type(own)(own.ts, own.t, own.x + 1.0, own.y, own.theta, own.v, own.omega)
    r = simulate(loaded, _Scripted(v=0.1), shifted)
    assert r.columns["x_ref"] == pytest.approx(own.x[:31] + 1.0)


def test_run_id_is_the_hash_of_what_determines_the_run():
    """The documented recipe: SHA-256 of the sorted JSON of the scenario (without an absent
    disturbance), the controller's name and parameters and the workbench version; 16 hex digits."""
    import hashlib
    import json

    from workbench._version import __version__
    from workbench.simulate import run_id_for

    loaded, ctl, _ = _paper()
    scenario = loaded.scenario.model_dump(mode="json")
    assert scenario.pop("disturbance") is None
    key = {"controller": "kanayama", "params": ctl.params, "scenario": scenario, "workbench": __version__}
    expected = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    assert run_id_for(loaded, ctl) == expected
