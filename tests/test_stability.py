"""Frozen-time stability and controllability along the reference, for the MPC and any other law."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from tests.mpc_reference import lstsq_gain
from workbench.controllers import ControllerContext, available, build
from workbench.robot import RobotParams
from workbench.scenario import load_scenario
from workbench.stability import COLUMNS, analyse, controllability, numerical_gain, pose_at_error, run_stability
from workbench.mpc.model import python_control_matrices, sampled_model
from workbench.trajectory import Circle, Line, sample

ROOT = Path(__file__).resolve().parents[1]
TS = 0.1
Q = np.diag([1.0, 40.0, 0.1])     # the documented MPC defaults (settings/mpc.toml)
R = np.diag([1e-3, 1e-3])
A_R = 0.65 * np.eye(3)


def ctx(traj, options=None) -> ControllerContext:  # type: ignore[no-untyped-def]
    return ControllerContext(RobotParams(), TS, sample(traj, TS, 60), dict(options or {}))


CIRCLE = Circle(name="circle", radius=0.5, speed=0.2)


def test_numerical_linearisation_of_kanayama_is_its_jacobian() -> None:
    """Central differences reproduce Kanayama's analytic K = [[K_x, 0, 0], [0, v_r K_y, |v_r| K_θ]]."""
    ctl = build("kanayama", ctx(CIRCLE))
    r = sample(CIRCLE, TS, 60).point(7)
    g = ctl.gains
    k, offset, smooth = numerical_gain(ctl, r)
    expect = np.array([[g.kx, 0.0, 0.0], [0.0, r.v * g.ky, abs(r.v) * g.ktheta]])
    assert np.allclose(k, expect, atol=1e-6)
    assert np.allclose(offset, 0.0, atol=1e-15) and smooth


def independent_mpc_gain(ref, k: int, h: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    """K(k) = ∂(v, ω)/∂e at e = 0 of the paper's MPC, from nothing of the controller: python-control's
    A, B of samples k … k+h−1 and a least-squares solve (tests/mpc_reference.py) give L with
    U* = L e; the command is the feedforward minus the first move, and both feedforwards
    (v_r cos e3, ω_r) and (v_r, ω_r cos e3) have zero derivative at e = 0, so K = −L[:2]."""
    idx = [min(i, len(ref) - 1) for i in range(k, k + h)]
    a, b = python_control_matrices(ref.v[idx], ref.omega[idx], TS, "euler")
    return -lstsq_gain(a, b, Q, R, A_R)[:2]


@pytest.mark.parametrize("ff", ["klancar", "paper_eq19"])
def test_numerical_linearisation_of_mpc_equals_an_independent_gain(ff: str) -> None:
    """Central differences of the MPC's step() give the gain solved independently.

    Bound: central differences with δ = 1e-6 err by O(δ²) (the law is smooth) plus rounding of
    the pose ↔ error rotation, ~1e-16·|K|·|pose|/δ with |K| ≈ 60: ~1e-8 at worst; measured 9e-10.
    1e-7 keeps a margin of 10 over the worst case."""
    ref = sample(CIRCLE, TS, 60)
    ctl = build("mpc", ctx(CIRCLE, {"feedforward": ff, "horizon": 6}))
    k, _, smooth = numerical_gain(ctl, ref.point(12), delta=1e-6)
    assert np.abs(k - independent_mpc_gain(ref, 12, 6)).max() < 1e-7 and smooth


def test_poles_are_eigenvalues_of_a_minus_bk() -> None:
    """Recorded poles are the eigenvalues of A(k) − B(k)K(k) with python-control's A(k), B(k) and
    the independently solved K(k) (to 1e-9: two eigen-solves of matrices equal to ~1e-12)."""
    ctl = build("mpc", ctx(CIRCLE))
    ref = sample(CIRCLE, TS, 60)
    table = analyse(ctl, ref, TS, 20)
    for k in (0, 9, 19):
        d = sampled_model(ref.v[k], ref.omega[k], TS, "euler")
        eig = np.linalg.eigvals(d.A - d.B @ independent_mpc_gain(ref, k, 4))
        rec = np.array([complex(table.columns[f"pole{i}_re"][k], table.columns[f"pole{i}_im"][k]) for i in (1, 2, 3)])
        assert np.allclose(np.sort_complex(eig), np.sort_complex(rec), atol=1e-9)
        assert table.columns["spectral_radius"][k] == pytest.approx(np.abs(eig).max(), abs=1e-9)


def test_controllability_lost_only_when_reference_stops() -> None:
    """(A, B) is controllable when moving or turning, and rank 2 at v_r = ω_r = 0."""
    for v, w, rank in [(0.2, 0.0, 3), (0.0, 1.0, 3), (-0.2, 0.5, 3), (0.0, 0.0, 2)]:
        d = sampled_model(v, w, TS)
        assert controllability(d.A, d.B, 1e-4)[0] == rank
    table = analyse(build("kanayama", ctx(Line(name="line", speed=0.0))), sample(Line(name="line", speed=0.0), TS, 10), TS)
    assert not table.columns["controllable"].any()


@pytest.fixture(scope="module")
def paper_and_figure8() -> dict[str, dict[str, object]]:
    names = ["mpc", "kanayama"]
    out = {}
    for sc in ("paper", "figure8"):
        _, tables = run_stability(ROOT / "scenarios" / f"{sc}.toml", names)
        out[sc] = {t.controller: t for t in tables}
    return out


def test_mpc_stable_along_figure8(paper_and_figure8) -> None:  # type: ignore[no-untyped-def]
    """On the figure-eight every frozen-time closed loop of the MPC has spectral radius < 1 (the
    claim; measured at most 0.71, just above the desired decay A_r = 0.65·I), and each step's
    recorded radius is that of python-control's A(k) − B(k)·K(k) with K solved independently."""
    t = paper_and_figure8["figure8"]["mpc"]
    rho = t.columns["spectral_radius"]
    assert rho.max() < 1.0
    assert len(t.unstable_steps) == 0 and len(t.uncontrollable_steps) == 0
    ref = load_scenario(ROOT / "scenarios" / "figure8.toml").reference()
    for k in range(0, len(rho), 10):
        d = sampled_model(ref.v[k], ref.omega[k], TS, "euler")
        assert rho[k] == pytest.approx(np.abs(np.linalg.eigvals(d.A - d.B @ independent_mpc_gain(ref, k, 4))).max(),
                                       abs=1e-9)


def test_paper_cusps_flagged(paper_and_figure8) -> None:  # type: ignore[no-untyped-def]
    """On Eq. 30 controllability is lost exactly at the cusp samples (t = 7.5 s, 22.5 s), where the
    MPC's spectral radius reaches 1 (e2 cannot be influenced); everywhere else it is < 1."""
    for name in ("mpc", "kanayama"):
        t = paper_and_figure8["paper"][name]
        assert t.uncontrollable_steps.tolist() == [75, 225]
    mpc = paper_and_figure8["paper"]["mpc"]
    assert set(mpc.unstable_steps.tolist()) <= {75, 225}
    rho = mpc.columns["spectral_radius"]
    assert rho[np.setdiff1d(np.arange(len(rho)), [75, 225])].max() < 1.0
    # At v_r = ω_r = 0, B's e2 row is zero and A = I: e2 is an eigenvector with eigenvalue exactly 1.
    # The cusp samples have |v_r| ≤ 2.2e-4 m/s (sampled 7.5 s and 22.5 s), which moves that
    # eigenvalue by O(|v_r|·Ts·|K|) ≲ 2.2e-4·0.1·60 ≈ 1.3e-3 at most (measured 1.2e-5): bound 2e-3.
    assert np.abs(load_scenario(ROOT / "scenarios" / "paper.toml").reference().v[[75, 225]]).max() < 2.5e-4
    assert rho[[75, 225]].min() == pytest.approx(1.0, abs=2e-3)


def test_pose_at_error_round_trip() -> None:
    """pose_at_error is the inverse of the tracking error (random cases)."""
    from workbench.tracking import tracking_error

    rng = np.random.default_rng(0)
    ref = sample(CIRCLE, TS, 60)
    for _ in range(20):
        r = ref.point(int(rng.integers(0, 60)))
        e = rng.uniform(-1, 1, 3)
        p = pose_at_error(r, e)
        assert np.allclose(tracking_error(p.x, p.y, p.theta, r.x, r.y, r.theta)[:3], e, atol=1e-12)


def controllers_to_check() -> list[str]:
    return [n for n in ("mpc", "kanayama", "fuzzy") if n in available()]


@pytest.mark.parametrize("scenario", ["paper", "figure8"])
def test_cli_writes_csv_and_figure(cli, tmp_path: Path, scenario: str) -> None:  # type: ignore[no-untyped-def]
    """workbench stability writes one CSV (a row per step) and one PNG per controller."""
    names = controllers_to_check()
    args = ["stability", f"scenarios/{scenario}.toml", "--out", str(tmp_path)]
    for n in names:
        args += ["--controller", n]
    res = cli(*args)
    assert res.returncode == 0, res.stderr
    for n in names:
        with open(tmp_path / f"stability_{n}.csv", newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        assert tuple(rows[0]) == COLUMNS and len(rows) == 302
        png = tmp_path / f"stability_{n}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"{n:10s} {scenario}: max spectral radius" in res.stdout


def test_cli_unknown_controller_exit_2(cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """An unknown controller is one located line and exit 2, nothing written."""
    res = cli("stability", "scenarios/paper.toml", "--controller", "mcp", "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "unknown controller 'mcp'" in res.stderr and "did you mean 'mpc'" in res.stderr
