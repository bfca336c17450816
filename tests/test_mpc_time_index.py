"""The MPC predicts sample k with the model of samples k, k+1, …, k+h−1 (REFERENCE.md: A(k+i) from
the known future reference speeds), checked against a gain solved independently from
python-control's matrices of exactly those samples (tests/mpc_reference.py)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.mpc_reference import lstsq_gain
from workbench.controllers import ControllerContext, build
from workbench.mpc.model import python_control_matrices
from workbench.robot import RobotParams
from workbench.trajectory import Reference

TS = 0.1
Q = np.diag([1.0, 40.0, 0.1])     # the documented defaults (settings/mpc.toml)
R = np.diag([1e-3, 1e-3])
A_R = 0.65 * np.eye(3)
N = 30


def reference(seed: int = 4) -> Reference:
    """A reference whose speeds change a lot from sample to sample, so a model one sample early or
    late gives a clearly different gain (positions do not enter the gain)."""
    rng = np.random.default_rng(seed)
    v, w = rng.uniform(-0.5, 0.5, N), rng.uniform(-6.0, 6.0, N)
    t = np.arange(N) * TS
    return Reference(TS, t, np.zeros(N), np.zeros(N), np.zeros(N), v, w)


def independent_gain(ref: Reference, samples: list[int], method: str = "euler") -> np.ndarray:
    a, b = python_control_matrices(ref.v[samples], ref.omega[samples], TS, method)
    return lstsq_gain(a, b, Q, R, A_R)


# Agreement bound: the controller's closed form and the least-squares reference solve the same
# problem in double precision; the Hessian's condition number on these references is at most
# ~3e3 (h ≤ 7, R = 1e-3·I against Q up to 40), so they should agree to ~1e-16·3e3 ≈ 3e-13 relative
# (measured: 3e-14). 1e-10 leaves a margin of 300, while a model one sample early or late moves
# the gain by more than 1e-2 relative on this reference (asserted below as > 1e4 · BOUND).
BOUND = 1e-10


@pytest.mark.parametrize("horizon", [1, 4, 7])
@pytest.mark.parametrize("k", [0, 5, 13])
def test_horizon_gain_uses_samples_k_to_k_plus_h_minus_1(horizon: int, k: int) -> None:
    ref = reference()
    ctl = build("mpc", ControllerContext(RobotParams(), TS, ref, {"horizon": horizon}))
    expected = independent_gain(ref, list(range(k, k + horizon)))
    got = ctl.horizon_gain(k)
    scale = np.abs(expected).max()
    assert np.abs(got - expected).max() <= BOUND * scale
    for shifted in (k - 1, k + 1):                # a one-sample delay or advance is far outside the bound
        if shifted >= 0:
            other = independent_gain(ref, list(range(shifted, shifted + horizon)))
            assert np.abs(other - expected).max() > 1e4 * BOUND * scale


@pytest.mark.parametrize("k", [N - 3, N - 1])
def test_past_the_sampled_reference_the_last_sample_repeats(k: int) -> None:
    ref = reference()
    ctl = build("mpc", ControllerContext(RobotParams(), TS, ref, {"horizon": 5}))
    samples = [min(i, N - 1) for i in range(k, k + 5)]
    expected = independent_gain(ref, samples)
    assert np.abs(ctl.horizon_gain(k) - expected).max() <= BOUND * np.abs(expected).max()


def test_frozen_a_uses_sample_k_for_the_whole_horizon() -> None:
    ref = reference()
    ctl = build("mpc", ControllerContext(RobotParams(), TS, ref, {"horizon": 4, "frozen_a": True}))
    for k in (0, 9, N - 1):
        expected = independent_gain(ref, [k] * 4)
        assert np.abs(ctl.horizon_gain(k) - expected).max() <= BOUND * np.abs(expected).max()


@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_other_discretisations_index_the_same_samples(method: str) -> None:
    ref = reference(7)
    ctl = build("mpc", ControllerContext(RobotParams(), TS, ref, {"horizon": 4, "discretisation": method}))
    expected = independent_gain(ref, [6, 7, 8, 9], method)
    assert np.abs(ctl.horizon_gain(6) - expected).max() <= BOUND * np.abs(expected).max()


def test_the_command_uses_the_first_move_of_that_gain() -> None:
    """step() at sample k: (v, ω) = (v_r cos e3, ω_r) − L[:2] e(k), with L the independent gain."""
    from workbench.stability import pose_at_error

    ref = reference()
    ctl = build("mpc", ControllerContext(RobotParams(), TS, ref))
    k, e = 11, np.array([0.03, -0.02, 0.1])
    r = ref.point(k)
    v, w = ctl.step(r.t, pose_at_error(r, e), r)
    u = independent_gain(ref, list(range(k, k + 4)))[:2] @ e
    # |L| ≲ 1e2 and |e| ≤ 0.1 here, so BOUND-relative agreement of L is ~1e-9 in (v, ω)
    assert (v, w) == pytest.approx((r.v * np.cos(e[2]) - u[0], r.omega - u[1]), abs=1e-9)
