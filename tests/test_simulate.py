"""The simulation loop: recorded columns, limits from rest, timing, run ids, NaN handling."""

import math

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
