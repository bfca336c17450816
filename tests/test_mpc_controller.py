"""The MPC controllers: feedback signs, the shipped scenarios, and the constrained variant's limits."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from workbench.controllers import ControllerContext, build
from workbench.kinematics import INTEGRATORS
from workbench.robot import Pose, RobotParams
from workbench.runner import run_scenario
from workbench.stability import pose_at_error
from workbench.tracking import tracking_error
from workbench.trajectory import Circle, Line, sample

ROOT = Path(__file__).resolve().parents[1]
TS = 0.1


def context(traj, options=None) -> ControllerContext:  # type: ignore[no-untyped-def]
    return ControllerContext(RobotParams(), TS, sample(traj, TS, 200), dict(options or {}))


LINE = Line(name="line", speed=0.2)
CIRCLE = Circle(name="circle", radius=0.5, speed=0.2)


@pytest.mark.parametrize("name", ["mpc", "mpc_qp"])
@pytest.mark.parametrize("traj", [LINE, CIRCLE], ids=["line", "circle"])
@pytest.mark.parametrize("channel, sign", [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0)])
def test_each_feedback_channel_reduces_its_error(name: str, traj, channel: int, sign: float) -> None:  # type: ignore[no-untyped-def]
    """Starting with an error in one channel only, the closed loop shrinks that error within 2 s.

    The law aims at e(k+i) = 0.65^i·e(k), i.e. 0.65^20 ≈ 2e-4·e0 after 20 samples; R > 0 and the
    kinematics make the real loop slower (measured: at most 0.6 % of e0 left). Asking for 20 %
    checks the sign and rough size of every channel's feedback, not a tuning."""
    ctl = build(name, context(traj))
    ref = sample(traj, TS, 200)
    e0 = np.zeros(3)
    e0[channel] = sign * (0.05 if channel < 2 else 0.3)
    p = pose_at_error(ref.point(0), e0)
    x, y, th = p.x, p.y, p.theta
    ctl.reset()
    arc = INTEGRATORS["arc"]
    for k in range(20):
        r = ref.point(k)
        v, w = ctl.step(r.t, Pose(x, y, th), r)
        x, y, th = arc(x, y, th, v, w, TS)
    e = tracking_error(x, y, th, *(ref.point(20)[2:5]))
    assert abs(e[channel]) < 0.2 * abs(e0[channel])


@pytest.mark.parametrize("v_r", [0.2, -0.2])
def test_feedback_signs_of_the_first_move(v_r: float) -> None:
    """Reference ahead → faster; reference to the left (moving forward) or heading left → turn left."""
    from workbench.trajectory import RefPoint

    ctl = build("mpc", context(LINE))
    k = 10
    r0 = sample(LINE, TS, 200).point(k)
    r = RefPoint(r0.k, r0.t, r0.x, r0.y, r0.theta, v_r, 0.0)
    ctl._v[:] = v_r  # the reference speeds the model is built from
    for e, check in [((0.05, 0, 0), lambda v, w: v > v_r and abs(w) < 1e-9),
                     ((0, 0.05, 0), lambda v, w: w * v_r > 0),
                     ((0, 0, 0.1), lambda v, w: w > 0)]:
        v, w = ctl.step(r.t, pose_at_error(r, np.array(e, dtype=float)), r)
        assert check(v, w), (e, v, w)


def test_command_is_feedforward_minus_first_move() -> None:
    """At zero error the command is exactly the feedforward (v_r cos 0, ω_r); Eq. 19 variant too."""
    for ff in ("klancar", "paper_eq19"):
        ctl = build("mpc", context(CIRCLE, {"feedforward": ff}))
        r = sample(CIRCLE, TS, 200).point(5)
        v, w = ctl.step(r.t, Pose(r.x, r.y, r.theta), r)
        assert v == pytest.approx(r.v, abs=1e-15) and w == pytest.approx(r.omega, abs=1e-15)


def test_feedforward_variants_differ_off_the_reference() -> None:
    """With a heading error the two feedforward variants give different commands."""
    r = sample(CIRCLE, TS, 200).point(5)
    pose = pose_at_error(r, np.array([0.0, 0.0, 0.5]))
    out = [build("mpc", context(CIRCLE, {"feedforward": ff})).step(r.t, pose, r) for ff in ("klancar", "paper_eq19")]
    assert out[0][0] == pytest.approx(out[1][0] + r.v * (math.cos(0.5) - 1.0))
    assert out[0][1] != pytest.approx(out[1][1])


def test_frozen_a_holds_a_k() -> None:
    """With frozen_a every A(k+i) is A(k); without, A follows the reference speeds."""
    ref = sample(Circle(name="circle", radius=0.5, speed=0.2), TS, 50)
    ctx = ControllerContext(RobotParams(), TS, ref, {"frozen_a": True, "horizon": 6})
    frozen = build("mpc", ctx)
    a, _ = frozen.model(3)
    assert all(np.array_equal(a[0], a[i]) for i in range(6))
    ramp = sample(Line(name="line", speed=0.2), TS, 50)
    moving = build("mpc", ControllerContext(RobotParams(), TS, ramp, {"horizon": 3}))
    moving._v[:] = np.arange(len(moving._v)) * 0.01
    a2, _ = moving.model(3)
    assert a2[0][1, 2] != a2[2][1, 2]


def test_params_are_json_ready_with_settings_hash() -> None:
    """params record every setting and the settings file's hash."""
    ctl = build("mpc", context(LINE, {"settings": str(ROOT / "settings" / "mpc.toml")}))
    json.dumps(ctl.params)
    assert ctl.params["horizon"] == 4 and len(ctl.params["settings_sha256"]) == 64
    assert ctl.params["q"] == [[1.0, 0.0, 0.0], [0.0, 40.0, 0.0], [0.0, 0.0, 0.1]]


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, str], object]:
    out = {}
    for sc in ("figure8", "paper"):
        for r in run_scenario(ROOT / "scenarios" / f"{sc}.toml", ["mpc", "mpc_qp"]):
            out[(sc, r.controller)] = r
    return out


def test_figure8_converges_and_tracks(runs) -> None:  # type: ignore[no-untyped-def]
    """On Klančar's figure-eight the MPC converges and then tracks within a few millimetres.

    Provenance: measured here (Klančar's start, 0.1 m from the reference, from rest): total error
    1.21 m, settling time 0.8 s, largest error after 5 s 1.7 mm. For scale, the frozen-time loop
    contracts by ρ ≤ 0.71 per sample (test_stability) and the Euler model's one-step error is
    O(Ts²·v_r·ω_r) ~ 1e-3 m on this path. Bounds: 2 m, 3 s, 5 mm: margins of 1.7–4 that still fail
    a controller that stops tracking or converges several times slower."""
    r = runs[("figure8", "mpc")]
    c = r.columns
    assert r.metrics["total_error"] < 2.0
    assert c["range_error"][c["t"] >= 5.0].max() < 5e-3
    assert r.metrics["settling_time"] < 3.0


@pytest.mark.parametrize("name", ["mpc", "mpc_qp"])
def test_paper_runs_through_both_cusps(runs, name: str) -> None:  # type: ignore[no-untyped-def]
    """On Eq. 30 (cusps at 7.5 s and 22.5 s, v_r ≈ 0) the run is finite everywhere and stays on track.

    The sampled reference really stops there (|v_r| < 1e-3 m/s; measured 7e-5 and 2e-4). "On track"
    is 2 cm, a quarter of the settling band's 5 cm: measured at most 5.4 mm (mpc) near the cusps and
    7.1 mm from t = 6 s on, so a loss of the track at a cusp (the failure this guards) fails."""
    r = runs[("paper", name)]
    c = r.columns
    for key in ("x", "y", "theta", "v_cmd", "omega_cmd", "range_error"):
        assert np.isfinite(c[key]).all(), key
    assert np.isfinite(np.array([v for v in r.diagnostics.values()])).all()
    t = c["t"]
    for cusp in (7.5, 22.5):
        near = (t > cusp - 1.0) & (t < cusp + 1.0)
        assert np.abs(c["v_ref"][near]).min() < 1e-3
        assert c["range_error"][near].max() < 0.02
    assert c["range_error"][t >= 6.0].max() < 0.02


@pytest.mark.parametrize("scenario", ["figure8", "paper"])
def test_constrained_variant_never_violates_a_limit(runs, scenario: str) -> None:  # type: ignore[no-untyped-def]
    """mpc_qp's own commands respect |v| <= S_max, |ω| <= Ω_max and |Δ wheel| <= β_max·Ts, so Eqs. 9–10 never act."""
    c = runs[(scenario, "mpc_qp")].columns
    rb = RobotParams(axle_length=1.0 / 13.0)
    v, w = c["v_cmd"], c["omega_cmd"]
    assert np.abs(v).max() <= rb.s_max
    assert np.abs(w).max() <= rb.omega_max
    half = 0.5 * rb.axle_length
    for wheel in (v + half * w, v - half * w):
        change = np.diff(np.concatenate(([0.0], wheel)))   # the scenarios start at rest
        assert np.abs(change).max() <= rb.max_wheel_acceleration * TS
    assert not c["saturated"].any() and not c["accel_limited"].any()
    assert (runs[(scenario, "mpc_qp")].diagnostics["qp_status"] == 1).all()


def test_unconstrained_variant_relies_on_eqs_9_10(runs) -> None:  # type: ignore[no-untyped-def]
    """The paper's MPC asks for more than the robot can do on Eq. 30; the loop's limits cut it."""
    c = runs[("paper", "mpc")].columns
    assert np.abs(c["v_cmd"]).max() > 0.5 or np.abs(c["omega_cmd"]).max() > 13.0
    assert c["saturated"].any() and c["accel_limited"].any()


def test_qp_equals_closed_form_when_no_limit_is_active() -> None:
    """Away from the limits the constrained first move is the closed form's (to solver tolerance)."""
    ctx = context(CIRCLE)
    closed, qp = build("mpc", ctx), build("mpc_qp", ctx)
    ref = sample(CIRCLE, TS, 200)
    r = ref.point(10)
    qp._prev = (r.v + 0.5 * r.omega / 13.0, r.v - 0.5 * r.omega / 13.0)   # wheels as at the reference
    pose = pose_at_error(r, np.array([0.002, -0.001, 0.003]))
    assert qp.step(r.t, pose, r) == pytest.approx(closed.step(r.t, pose, r), abs=1e-4)
    assert qp.diagnostics["qp_status"] == 1 and qp.diagnostics["qp_iterations"] >= 1


def test_qp_diagnostics_are_recorded(runs) -> None:  # type: ignore[no-untyped-def]
    """Per-step solver status and iterations are diagnostics columns."""
    d = runs[("paper", "mpc_qp")].diagnostics
    assert set(d) == {"u1", "u2", "qp_status", "qp_iterations"}
    assert (d["qp_iterations"] > 0).all()


def test_constrained_variant_starts_from_the_scenarios_wheel_speeds(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A run that starts moving: mpc_qp bounds its first wheel change from the scenario's initial
    wheel speeds, so Eq. 10 never has to act, not even on the first samples."""
    from workbench.runner import run_scenario

    text = (ROOT / "scenarios" / "figure8.toml").read_text().replace("wheel_speeds = [0.0, 0.0]", "wheel_speeds = [0.4, 0.4]")
    assert "wheel_speeds = [0.4, 0.4]" in text
    (tmp_path / "moving.toml").write_text(text)
    result, = run_scenario(tmp_path / "moving.toml", ["mpc_qp"])
    c = result.columns
    assert not c["accel_limited"].any() and not c["saturated"].any()
    rb = RobotParams(axle_length=1.0 / 13.0)
    right = c["v_cmd"] + 0.5 * rb.axle_length * c["omega_cmd"]
    assert abs(right[0] - 0.4) <= rb.max_wheel_acceleration * TS + 1e-9
