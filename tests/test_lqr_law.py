"""The LQR baseline's command, model, gains past the reference, held gains and refusals, each
against independent truth: python-control's sampled model (``control.sample_system``, not the
fast path of workbench.mpc.discrete), the Riccati recursion run to its limit (not the DARE solver
``control.dlqr`` that the law uses), the feedforward laws of the paper written out here, and
messages worked out by hand."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from tests.test_lqr import riccati_iteration
from workbench.controllers import ControllerContext, build
from workbench.errors import InputError
from workbench.mpc import riccati
from workbench.mpc.model import sampled_model
from workbench.mpc.riccati import gain_schedule
from workbench.robot import Pose, RobotParams
from workbench.stability import pose_at_error
from workbench.trajectory import Reference, RefPoint

Q = np.diag([1.0, 40.0, 0.1])        # the documented defaults (settings/mpc.toml)
R = np.diag([1e-3, 1e-3])
TS = 0.1

# Agreement of two ways to the same infinite-horizon gain: the DARE solver and the recursion run
# until P changes by < 1e-13 relative. The closed loops contract by ρ ≤ 0.9 per step here, so the
# recursion's gain is within ~1e-12 of its limit; measured differences 1e-9 at most (the DARE's
# own accuracy on Q/R = 4e4). 1e-7 is the bound test_lqr.py uses, for the same reason.
GAIN_TOL = 1e-7


def independent_gain(v_r: float, omega_r: float, method: str = "euler", q: np.ndarray = Q,
                     r: np.ndarray = R) -> np.ndarray:
    d = sampled_model(v_r, omega_r, TS, method)
    return riccati_iteration(np.asarray(d.A), np.asarray(d.B), q, r)


def reference(v: list[float], w: list[float]) -> Reference:
    n = len(v)
    t = np.arange(n) * TS
    return Reference(ts=TS, t=t, x=0.3 * t, y=np.zeros(n), theta=np.zeros(n), v=np.asarray(v, float),
                     omega=np.asarray(w, float))


def lqr(ref: Reference, options: dict | None = None, source: str = "argument --set"):  # type: ignore[no-untyped-def]
    return build("lqr", ControllerContext(RobotParams(), TS, ref, dict(options or {}), source))


V = [0.2, -0.3, 0.45, 0.1, 0.25]
W = [0.5, 1.2, -2.0, 0.0, -0.7]


@pytest.mark.parametrize("ff", ["klancar", "paper_eq19"])
@pytest.mark.parametrize("method", ["euler", "zoh", "tustin"])
def test_the_command_is_the_feedforward_plus_k_times_the_error(ff: str, method: str) -> None:
    """(v, ω) = (v_ff, ω_ff) − u with u = −K(k) e and K(k) the infinite-horizon gain of python-control's
    model at sample k; the feedforward of the paper (Eq. 15, Klančar's code: v_r cos e3, ω_r; Eq. 19
    as printed: v_r, ω_r cos e3). The error (0.04, −0.03, 0.25) makes every entry of K count."""
    ref = reference(V, W)
    ctl = lqr(ref, {"feedforward": ff, "discretisation": method})
    e = np.array([0.04, -0.03, 0.25])
    for k in range(len(V)):
        r = ref.point(k)
        v, w = ctl.step(r.t, pose_at_error(r, e), r)
        u = -independent_gain(V[k], W[k], method) @ e
        v_ff, w_ff = (V[k] * math.cos(e[2]), W[k]) if ff == "klancar" else (V[k], W[k] * math.cos(e[2]))
        # |K| ≲ 60, |e| ≤ 0.25: GAIN_TOL on K is ≲ 2e-8 in (v, ω); the pose ↔ error rotation adds 1e-16
        assert (v, w) == pytest.approx((v_ff - u[0], w_ff - u[1]), abs=5e-8)
        assert ctl.diagnostics["u1"] == pytest.approx(u[0], abs=5e-8)
        assert ctl.diagnostics["u2"] == pytest.approx(u[1], abs=5e-8)
        assert ctl.diagnostics["gain_held"] == 0.0
        assert set(ctl.diagnostics) == set(ctl.diagnostic_names) == {"u1", "u2", "gain_held"}


def test_each_channel_of_the_error_reaches_both_commands_through_its_own_gain_entry() -> None:
    """On a turning reference every entry of K is non-zero, and a unit error in channel j moves
    (v, ω) by exactly −(column j of −K) = K[:, j] from the feedforward (e3 = 0: the feedforward is
    (v_r, ω_r) for both laws)."""
    ref = reference([0.3], [1.5])
    ctl = lqr(ref)
    r = ref.point(0)
    k = independent_gain(0.3, 1.5)
    assert np.abs(k).min() > 1e-3
    for j in (0, 1):                       # e3 = 0 keeps the feedforward at (v_r, ω_r)
        e = np.zeros(3)
        e[j] = 0.01
        v, w = ctl.step(r.t, pose_at_error(r, e), r)
        assert (v - 0.3, w - 1.5) == pytest.approx(tuple(0.01 * k[:, j]), abs=1e-9)


def test_at_zero_error_the_command_is_the_reference() -> None:
    ref = reference(V, W)
    ctl = lqr(ref)
    for k in range(len(V)):
        r = ref.point(k)
        assert ctl.step(r.t, Pose(r.x, r.y, r.theta), r) == (V[k], W[k])


def test_past_the_sampled_reference_the_last_gain_and_model_hold() -> None:
    """A sample index past the reference (a run longer than its reference) uses the last sample."""
    ref = reference(V, W)
    ctl = lqr(ref, {"discretisation": "zoh"})
    last = independent_gain(V[-1], W[-1], "zoh")
    for k in (len(V) - 1, len(V), len(V) + 7):
        np.testing.assert_allclose(ctl.command_gain(k), last, rtol=GAIN_TOL, atol=GAIN_TOL)
        a, b = ctl.model(k)
        d = sampled_model(V[-1], W[-1], TS, "zoh")
        assert a.shape == (1, 3, 3) and b.shape == (1, 3, 2)
        # the fast path equals control.sample_system to 1e-12 (test_mpc_model)
        assert np.abs(a[0] - d.A).max() < 1e-12 and np.abs(b[0] - d.B).max() < 1e-12
    r = ref.point(len(V) - 1)
    late = RefPoint(len(V) + 3, r.t + 0.3, r.x, r.y, r.theta, r.v, r.omega)
    e = np.array([0.02, 0.01, -0.1])
    v, w = ctl.step(late.t, pose_at_error(late, e), late)
    u = -last @ e
    assert (v, w) == pytest.approx((V[-1] * math.cos(e[2]) - u[0], W[-1] - u[1]), abs=5e-8)
    assert ctl.diagnostics["gain_held"] == 0.0


def test_model_and_command_gain_of_each_sample() -> None:
    """model(k) is python-control's model of sample k; command_gain(k) its infinite-horizon gain, and
    the frozen closed loop A − B K is Schur stable (what workbench.stability reads)."""
    ref = reference(V, W)
    ctl = lqr(ref, {"discretisation": "tustin"})
    for k in range(len(V)):
        a, b = ctl.model(k)
        assert a.shape == (1, 3, 3) and b.shape == (1, 3, 2)     # one frozen model, as documented
        d = sampled_model(V[k], W[k], TS, "tustin")
        assert np.abs(a[0] - d.A).max() < 1e-12 and np.abs(b[0] - d.B).max() < 1e-12
        gain = ctl.command_gain(k)
        np.testing.assert_allclose(gain, independent_gain(V[k], W[k], "tustin"), rtol=GAIN_TOL, atol=GAIN_TOL)
        assert np.abs(np.linalg.eigvals(d.A - d.B @ gain)).max() < 1.0


def test_weights_from_the_options_reach_the_gain() -> None:
    q, r = np.diag([2.0, 10.0, 0.5]), np.diag([0.01, 0.02])
    ref = reference([0.2], [0.8])
    ctl = lqr(ref, {"q": [2.0, 10.0, 0.5], "r": [0.01, 0.02]})
    np.testing.assert_allclose(ctl.command_gain(0), independent_gain(0.2, 0.8, q=q, r=r), rtol=GAIN_TOL, atol=GAIN_TOL)


def test_a_held_sample_is_recorded_and_uses_the_held_gain() -> None:
    """At v_r = ω_r = 0 the gain of the sample before is used and gain_held = 1 is recorded."""
    ref = reference([0.2, 0.0, 0.3], [0.4, 0.0, 0.0])
    ctl = lqr(ref)
    r = ref.point(1)
    e = np.array([0.05, 0.0, 0.0])
    v, w = ctl.step(r.t, pose_at_error(r, e), r)
    u = -independent_gain(0.2, 0.4) @ e
    assert (v, w) == pytest.approx((0.0 - u[0], 0.0 - u[1]), abs=5e-8)
    assert ctl.diagnostics["gain_held"] == 1.0
    assert ctl.held.tolist() == [False, True, False]


def test_params_are_the_four_lqr_settings_and_the_file_hash(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "mpc.toml"
    path.write_text('[mpc]\nhorizon = 9\nfeedforward = "paper_eq19"\n', encoding="utf-8")
    ctl = lqr(reference([0.2], [0.0]), {"settings": str(path), "discretisation": "zoh"})
    assert set(ctl.params) == {"q", "r", "feedforward", "discretisation", "settings_sha256"}
    assert ctl.params["feedforward"] == "paper_eq19" and ctl.params["discretisation"] == "zoh"
    assert ctl.params["q"] == [[1.0, 0.0, 0.0], [0.0, 40.0, 0.0], [0.0, 0.0, 0.1]]
    import hashlib

    assert ctl.params["settings_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert ctl.ts == TS and ctl.settings.horizon == 9     # the file is read whole; LQR ignores its horizon
    assert set(lqr(reference([0.2], [0.0])).params) == {"q", "r", "feedforward", "discretisation"}


def test_reset_forgets_the_diagnostics() -> None:
    ref = reference([0.2], [0.0])
    ctl = lqr(ref)
    r = ref.point(0)
    ctl.step(r.t, pose_at_error(r, np.array([0.1, 0.0, 0.0])), r)
    assert ctl.diagnostics
    ctl.reset()
    assert ctl.diagnostics == {}


def test_options_lqr_cannot_use_are_refused_word_for_word_in_their_source() -> None:
    with pytest.raises(InputError) as exc:
        lqr(reference([0.2], [0.0]), {"horizon": 3, "qp.max_iter": 5, "q": [1.0, 1.0, 1.0]}, "options of controller 'lqr'")
    assert str(exc.value).splitlines() == [
        "options of controller 'lqr': lqr.horizon: does not apply to LQR; valid: settings, q, r, feedforward, discretisation",
        "options of controller 'lqr': lqr.qp.max_iter: does not apply to LQR; valid: settings, q, r, feedforward, discretisation",
    ]


def test_bad_values_of_lqr_keys_are_located_by_the_settings_checks() -> None:
    with pytest.raises(InputError) as exc:
        lqr(reference([0.2], [0.0]), {"discretisation": "zho"}, "options of controller 'lqr'")
    assert str(exc.value).startswith("options of controller 'lqr': mpc.discretisation: unknown discretisation method 'zho'")


def test_a_reference_at_rest_throughout_is_refused_word_for_word() -> None:
    with pytest.raises(InputError) as exc:
        lqr(reference([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]), {}, "scenarios/rest.toml")
    assert str(exc.value) == ("scenarios/rest.toml: lqr: the error model is not stabilisable at any sample of the "
                              "reference (v_r = ω_r = 0 throughout: a reference at rest); LQR has no gain")


# --- gain_schedule ------------------------------------------------------------------------------


def test_held_samples_take_the_gain_of_the_nearest_earlier_sample_or_the_first_one() -> None:
    """Rest at the start takes the first solvable sample's gain; rest later the last one before it."""
    v = [0.0, 0.0, 0.2, 0.0, 0.35, 0.0, 0.0]
    w = [0.0, 0.0, 0.5, 0.0, -1.0, 0.0, 0.0]
    k, held = gain_schedule(np.array(v), np.array(w), TS, Q, R)
    assert held.tolist() == [True, True, False, True, False, True, True]
    first, second = independent_gain(0.2, 0.5), independent_gain(0.35, -1.0)
    for i, want in enumerate([first, first, first, first, second, second, second]):
        np.testing.assert_allclose(k[i], want, rtol=GAIN_TOL, atol=GAIN_TOL)
    assert np.abs(first - second).max() > 1.0        # the two gains are far apart: the choice shows


def refuse_doubling(monkeypatch: pytest.MonkeyPatch, samples: list[int] | None = None) -> None:
    """Make the doubling solver reject ``samples`` (all when None), so they take control.dlqr."""
    real = riccati.doubling

    def rejecting(a, b, q, r):  # type: ignore[no-untyped-def]
        k, ok = real(a, b, q, r)
        ok = ok.copy()
        ok[slice(None) if samples is None else samples] = False
        return np.where(ok[:, None, None], k, np.nan), ok

    monkeypatch.setattr(riccati, "doubling", rejecting)


def test_identical_operating_points_are_solved_once(monkeypatch: pytest.MonkeyPatch) -> None:
    refuse_doubling(monkeypatch)
    calls = []
    real = control.dlqr

    def counting(*args):  # type: ignore[no-untyped-def]
        calls.append(args)
        return real(*args)

    monkeypatch.setattr(riccati.control, "dlqr", counting)
    v = np.array([0.2, 0.2, 0.3, 0.2, 0.3, 0.3])
    w = np.array([0.5, 0.5, 0.5, 0.5, 0.5, -0.5])
    k, held = gain_schedule(v, w, TS, Q, R)
    assert len(calls) == 3 and not held.any()
    np.testing.assert_array_equal(k[0], k[3])
    for i in range(6):
        np.testing.assert_allclose(k[i], independent_gain(v[i], w[i]), rtol=GAIN_TOL, atol=GAIN_TOL)


@pytest.mark.parametrize("error", [np.linalg.LinAlgError("singular"), ValueError("no solution"),
                                   control.ControlArgument("not stabilisable")])
def test_a_sample_whose_riccati_solve_fails_is_held(monkeypatch: pytest.MonkeyPatch, error: Exception) -> None:
    """Each way control.dlqr reports 'no stabilising solution' holds that sample (the solver's other
    errors are not swallowed)."""
    real = control.dlqr

    def failing_at_negative_speed(a, b, q, r):  # type: ignore[no-untyped-def]
        if a[1, 2] < 0:                           # v_r·Ts < 0: the sample chosen to fail
            raise error
        return real(a, b, q, r)

    monkeypatch.setattr(riccati.control, "dlqr", failing_at_negative_speed)
    refuse_doubling(monkeypatch, [1])
    k, held = gain_schedule(np.array([0.2, -0.2, 0.3]), np.array([0.0, 0.0, 0.0]), TS, Q, R)
    assert held.tolist() == [False, True, False]
    np.testing.assert_array_equal(k[1], k[0])


def test_another_solver_error_is_not_swallowed(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(*args):  # type: ignore[no-untyped-def]
        raise TypeError("a bug")

    monkeypatch.setattr(riccati.control, "dlqr", broken)
    refuse_doubling(monkeypatch)
    with pytest.raises(TypeError, match="a bug"):
        gain_schedule(np.array([0.2]), np.array([0.0]), TS, Q, R)


def test_scalars_and_lists_are_one_or_more_samples_and_euler_is_the_default() -> None:
    k, held = gain_schedule(0.2, 0.5, TS, Q, R)            # type: ignore[arg-type]
    assert k.shape == (1, 2, 3) and held.shape == (1,) and held.dtype == bool
    np.testing.assert_allclose(k[0], independent_gain(0.2, 0.5, "euler"), rtol=GAIN_TOL, atol=GAIN_TOL)
    k2, _ = gain_schedule([0.2, 0.4], [0.5, 0.5], TS, Q, R, "zoh")      # type: ignore[arg-type]
    np.testing.assert_allclose(k2[1], independent_gain(0.4, 0.5, "zoh"), rtol=GAIN_TOL, atol=GAIN_TOL)
    # zoh's gain differs from euler's by far more than the tolerance: the method is really used
    assert np.abs(independent_gain(0.4, 0.5, "zoh") - independent_gain(0.4, 0.5, "euler")).max() > 1e-3


def test_gain_schedule_refuses_a_reference_at_rest_word_for_word() -> None:
    with pytest.raises(ValueError) as exc:
        gain_schedule(np.zeros(3), np.zeros(3), TS, Q, R)
    assert str(exc.value) == ("the error model is not stabilisable at any sample of the reference "
                              "(v_r = ω_r = 0 throughout: a reference at rest); LQR has no gain")


def test_speeds_of_any_shape_and_precision_are_samples_in_double_precision() -> None:
    """Speeds given as a column (a DataFrame's values) or in single precision (a float32 Parquet
    column) are the same samples: the gains equal those of the flat float64 values exactly, because
    float32 → float64 widening is exact and the model is then built in double precision (a model
    built in float32 would move A by ~1e-8 and the gains with it)."""
    v32 = np.array([0.2, 0.35, -0.3], dtype=np.float32)
    w32 = np.array([0.5, 1.3, -0.7], dtype=np.float32)
    v64, w64 = v32.astype(float), w32.astype(float)
    flat, _ = gain_schedule(v64, w64, TS, Q, R)
    for v, w in ((v32, w32), (v64[:, None], w64[:, None]), (v64[None, :], w64[:, None])):
        k, held = gain_schedule(v, w, TS, Q, R)
        assert k.shape == (3, 2, 3) and held.shape == (3,)
        np.testing.assert_array_equal(k, flat)
    for i in range(3):
        np.testing.assert_allclose(flat[i], independent_gain(float(v64[i]), float(w64[i])), rtol=GAIN_TOL, atol=GAIN_TOL)


def test_a_fresh_controller_has_no_diagnostics_yet() -> None:
    assert lqr(reference([0.2], [0.0])).diagnostics == {}


def test_past_the_reference_a_held_last_sample_is_recorded_as_held() -> None:
    """The reference stops at its last sample: a step past the end uses the gain held there (the one
    before) and records gain_held = 1."""
    ref = reference([0.2, 0.3, 0.0], [0.5, -0.4, 0.0])
    ctl = lqr(ref)
    r = ref.point(2)
    late = RefPoint(6, r.t + 0.4, r.x, r.y, r.theta, r.v, r.omega)
    e = np.array([0.02, 0.03, 0.1])
    v, w = ctl.step(late.t, pose_at_error(late, e), late)
    u = -independent_gain(0.3, -0.4) @ e
    assert (v, w) == pytest.approx((-u[0], -u[1]), abs=5e-8)
    assert ctl.diagnostics["gain_held"] == 1.0


def test_a_dotted_key_under_an_lqr_key_goes_to_the_settings_checks() -> None:
    """Only the first part of a dotted key decides whether it is LQR's: ``q.x`` is a (malformed) Q,
    reported by the settings checks; ``qp.max_iter`` is the MPC's QP table, refused as not LQR's."""
    with pytest.raises(InputError) as exc:
        lqr(reference([0.2], [0.0]), {"q.x": 1.0}, "options of controller 'lqr'")
    assert str(exc.value) == "options of controller 'lqr': mpc.q: must be an array"


def test_speeds_stored_in_single_precision_give_the_double_precision_model() -> None:
    """A reference whose speeds are float32 (read from a float32 column) gives exactly the models and
    gains of the same values widened to float64: the law computes in double precision."""
    v32 = np.array([0.2, 0.35, -0.3], dtype=np.float32)
    w32 = np.array([0.5, 1.3, -0.7], dtype=np.float32)
    single = lqr(reference(list(v32), list(w32)))
    single_ref = Reference(TS, np.arange(3) * TS, np.zeros(3), np.zeros(3), np.zeros(3), v32, w32)
    ctl32 = lqr(single_ref)
    ctl64 = lqr(reference(list(v32.astype(float)), list(w32.astype(float))))
    for k in range(3):
        for a32, a64 in zip(ctl32.model(k), ctl64.model(k)):
            np.testing.assert_array_equal(a32, a64)
        np.testing.assert_array_equal(ctl32.command_gain(k), ctl64.command_gain(k))
        np.testing.assert_array_equal(single.command_gain(k), ctl64.command_gain(k))
