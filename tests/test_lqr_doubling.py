"""The batched doubling DARE solver of workbench.mpc.riccati against python-control's
``control.dlqr`` (SciPy's QZ solver, the reference the schedule's gains are defined by), and
against what a stabilising solution must satisfy."""

from __future__ import annotations

import control
import numpy as np
import pytest

from workbench.mpc import riccati
from workbench.mpc.discrete import DISCRETISATIONS
from workbench.mpc.riccati import doubling, gain_schedule
from workbench.scenario import load_scenario

Q = np.diag([1.0, 40.0, 0.1])
R = np.diag([1e-3, 1e-3])
# control.dlqr's own accuracy on these weights (Q/R up to 4e4) is ~1e-9 relative (tests/test_lqr_law.py
# measures it against the Riccati recursion); two solvers of the same equation agree to a few times that.
TOL = 1e-7


def dlqr_gains(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    return np.array([control.dlqr(a[k], b[k], q, r)[0] for k in range(a.shape[0])])


@pytest.mark.parametrize("scenario", ["scenarios/paper.toml", "scenarios/figure8.toml"])
@pytest.mark.parametrize("method", ["euler", "zoh", "tustin"])
def test_every_sample_of_the_shipped_references_equals_control_dlqr(scenario: str, method: str) -> None:
    ref = load_scenario(scenario).reference()
    step = max(1, len(ref.v) // 60)                       # 60 samples of each reference: dlqr is slow
    a, b = DISCRETISATIONS[method](ref.v[::step], ref.omega[::step], ref.ts)
    k, ok = doubling(a, b, Q, R)
    assert ok.all()
    np.testing.assert_allclose(k, dlqr_gains(a, b, Q, R), rtol=TOL, atol=TOL)


def test_random_weights_and_operating_points_equal_control_dlqr() -> None:
    rng = np.random.default_rng(7)
    v, w = rng.uniform(-0.6, 0.6, 40), rng.uniform(-3.0, 3.0, 40)
    a, b = DISCRETISATIONS["euler"](v, w, 0.1)
    for _ in range(3):
        m = rng.normal(size=(3, 3))
        q = m @ m.T + np.diag(rng.uniform(0.01, 50.0, 3))
        r = np.diag(rng.uniform(1e-4, 1.0, 2))
        k, ok = doubling(a, b, q, r)
        assert ok.all()
        np.testing.assert_allclose(k, dlqr_gains(a, b, q, r), rtol=TOL, atol=TOL)


def test_the_gains_solve_the_riccati_equation_and_stabilise_the_frozen_loop() -> None:
    a, b = DISCRETISATIONS["zoh"](np.array([0.3, -0.2]), np.array([1.0, -0.4]), 0.1)
    k, ok = doubling(a, b, Q, R)
    assert ok.all()
    for i in range(2):
        x = control.dare(a[i], b[i], Q, R)[0]                 # SciPy's solution of the same equation
        np.testing.assert_allclose(k[i], np.linalg.solve(R + b[i].T @ x @ b[i], b[i].T @ x @ a[i]), rtol=TOL, atol=TOL)
        assert np.abs(np.linalg.eigvals(a[i] - b[i] @ k[i])).max() < 1.0


def test_a_sample_at_rest_is_rejected_and_its_neighbours_kept() -> None:
    # v_r = ω_r = 0: e2 is uncontrollable with eigenvalue 1 and weighted by Q, no stabilising X exists
    a, b = DISCRETISATIONS["euler"](np.array([0.2, 0.0, 0.3]), np.array([0.5, 0.0, 0.5]), 0.1)
    k, ok = doubling(a, b, Q, R)
    assert ok.tolist() == [True, False, True]
    assert np.isnan(k[1]).all() and np.isfinite(k[[0, 2]]).all()
    with pytest.raises((np.linalg.LinAlgError, ValueError, control.ControlArgument)):
        control.dlqr(a[1], b[1], Q, R)                        # the reference agrees: no solution


def test_an_unconverged_solution_is_rejected_sample_by_sample(monkeypatch: pytest.MonkeyPatch) -> None:
    # One doubling step is far from converged on the error model: the residual check must refuse
    # it, and the schedule then takes control.dlqr's gain. With A = 0 one step is exact (X = Q,
    # K = 0), so in the same batch that sample is kept.
    a, b = DISCRETISATIONS["euler"](np.array([0.2, 0.3]), np.array([0.5, 0.1]), 0.1)
    a[1] = 0.0
    monkeypatch.setattr(riccati, "STEPS", 1)
    k, ok = doubling(a, b, Q, R)
    assert ok.tolist() == [False, True]
    assert np.isnan(k[0]).all() and np.array_equal(k[1], np.zeros((2, 3)))
    a, b = a[:1], b[:1]
    gains, held = gain_schedule(np.array([0.2]), np.array([0.5]), 0.1, Q, R)
    assert not held.any()
    np.testing.assert_allclose(gains[0], control.dlqr(a[0], b[0], Q, R)[0], rtol=TOL, atol=TOL)


def test_the_schedule_takes_doubling_gains_without_calling_dlqr(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args):  # type: ignore[no-untyped-def]
        raise AssertionError("control.dlqr called for a sample the doubling solved")

    ref = load_scenario("scenarios/paper.toml").reference()
    expected = dlqr_gains(*DISCRETISATIONS["euler"](ref.v[:5], ref.omega[:5], ref.ts), Q, R)
    monkeypatch.setattr(riccati.control, "dlqr", forbidden)
    gains, held = gain_schedule(ref.v, ref.omega, ref.ts, Q, R)
    assert not held.any() and gains.shape == (len(ref.v), 2, 3)
    np.testing.assert_allclose(gains[:5], expected, rtol=TOL, atol=TOL)


def test_a_solution_that_does_not_stabilise_is_rejected() -> None:
    # x(k+1) = 2x + u with no state weight: x = 0 solves the DARE (K = 0, the loop stays at 2) and
    # the doubling iteration from H = Q = 0 stays there; the stabilising solution is x = 3,
    # K = 2·3/(1 + 3) = 1.5 by hand, which control.dlqr finds.
    a, b, q, r = np.full((1, 1, 1), 2.0), np.ones((1, 1, 1)), np.zeros((1, 1)), np.ones((1, 1))
    k, ok = doubling(a, b, q, r)
    assert ok.tolist() == [False] and np.isnan(k).all()
    assert float(control.dlqr(a[0], b[0], q, r)[0][0, 0]) == pytest.approx(1.5, rel=1e-12)


def test_a_sample_with_no_solution_raises_no_warning() -> None:
    import warnings

    a, b = DISCRETISATIONS["euler"](np.zeros(2), np.zeros(2), 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, ok = doubling(a, b, Q, R)
    assert not ok.any()


def test_weights_given_as_integer_lists_give_the_float_gains() -> None:
    v, w = np.array([0.2, -0.4]), np.array([0.5, 2.0])
    ints = gain_schedule(v, w, 0.1, [[1, 0, 0], [0, 40, 0], [0, 0, 1]], [[1, 0], [0, 2]])[0]   # type: ignore[arg-type]
    floats = gain_schedule(v, w, 0.1, np.diag([1.0, 40.0, 1.0]), np.diag([1.0, 2.0]))[0]
    np.testing.assert_array_equal(ints, floats)


def test_a_reference_without_samples_is_refused_word_for_word() -> None:
    with pytest.raises(ValueError) as exc:
        gain_schedule(np.zeros(0), np.zeros(0), 0.1, Q, R)
    assert str(exc.value) == "the reference has no samples; LQR has no gain"


def test_the_residual_threshold_is_relative_to_max_one_and_x_sample_by_sample(monkeypatch: pytest.MonkeyPatch) -> None:
    # Scalar x+ = a·x + u, q = 0.5, r = 1, one doubling step: X₁ = q + a²q/(1 + q) by hand, whose
    # DARE residual |a²X − a²X²/(1 + X) + q − X| grows with a. Pick a (bisection on the hand formula)
    # where it is 1.5 × RESIDUAL and where it is 0.6 × RESIDUAL, with X < 1 so the scale is 1; a third
    # sample with a large X (no input) shares the batch and must not loosen the others' scale.
    monkeypatch.setattr(riccati, "STEPS", 1)
    q = 0.5

    def residual(a: float) -> float:
        x = q + a * a * q / (1.0 + q)
        return abs(a * a * x - a * a * x * x / (1.0 + x) + q - x)

    def a_for(target: float) -> float:
        lo, hi = 0.0, 0.5
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if residual(mid) < target else (lo, mid)
        return lo

    a_out, a_in = a_for(1.5 * riccati.RESIDUAL), a_for(0.6 * riccati.RESIDUAL)
    a = np.array([a_out, a_in, 1000.0]).reshape(3, 1, 1)
    b = np.array([1.0, 1.0, 0.0]).reshape(3, 1, 1)       # the third: no input, X₁ = q(1 + a²) = 5e5
    k, ok = doubling(a, b, np.array([[q]]), np.ones((1, 1)))
    assert ok.tolist() == [False, True, False]
    assert np.isnan(k[0]).all() and k[1, 0, 0] == pytest.approx(a_in * (x := q + a_in * a_in * q / (1.0 + q)) / (1.0 + x), rel=1e-12)
