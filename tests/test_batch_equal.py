"""The lockstep batch equals the one-run loop (workbench.simulate.simulate), run by run and step
by step, for every batched controller and every kind of disturbance.

Independent truth: the one-run loop, itself tested against closed-form and hand-calculated
truths elsewhere; the batch shares none of its per-step code (plant, kernels and the lockstep
loop are separate array implementations). Each batch mixes runs with different start poses,
limits, disturbance seeds and gains, so a value taken from the wrong run shows.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import ROOT
from workbench.batch import batch_reason, simulate_many
from workbench.controllers import ControllerContext, build
from workbench.disturbance import Disturbance
from workbench.scenario import LoadedScenario, load_scenario
from workbench.simulate import simulate

STEP_COLUMNS = ("x", "y", "theta", "v_cmd", "omega_cmd", "v", "omega", "wheel_speed_right", "wheel_speed_left",
                "e1", "e2", "e3", "range_error", "heading_error")
DISTURBANCES = {
    "none": None,
    "noise": Disturbance(pose_noise=[0.01, 0.02, 0.03], seed=3),
    "gain": Disturbance(wheel_gain=[0.97, 1.02]),
    "slip": Disturbance(slip=0.2, seed=11),
    "delay": Disturbance(delay=3),
    "all": Disturbance(pose_noise=[0.005, 0.005, 0.01], wheel_gain=[0.98, 1.0], slip=0.1, delay=2, seed=7),
}


def variants(scenario: str, count: int, dist: Disturbance | None, seed: int = 5) -> list[LoadedScenario]:
    """``count`` runs of ``scenario``: each its own start pose, disturbance seed and limits."""
    base = load_scenario(ROOT / "scenarios" / scenario)
    sc = base.scenario
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        pose = [sc.initial.pose[0] + rng.uniform(-1, 1), sc.initial.pose[1] + rng.uniform(-1, 1), rng.uniform(-3, 3)]
        robot = sc.robot.model_copy(update={"s_max": sc.robot.s_max * (1.0 + 0.2 * (i % 3))})
        limits = sc.limits.model_copy(update={"saturation": i % 4 != 1, "acceleration": i % 4 != 2})
        d = None if dist is None else dist.model_copy(update={"seed": dist.seed + i})
        update = {"initial": sc.initial.model_copy(update={"pose": pose}), "robot": robot, "limits": limits,
                  "disturbance": d}
        out.append(LoadedScenario(sc.model_copy(update=update), base.path, base.sha256))
    return out


_BUILT: dict[str, object] = {}


def controller(name: str, loaded: LoadedScenario, options: dict) -> object:
    """The controller (built once per law, options and trajectory: runs share it, as in a sweep)."""
    sc = loaded.scenario
    key = repr((name, sorted(options.items()), sc.trajectory, sc.simulation, sc.robot if name == "mpc_qp" else None))
    if key not in _BUILT:
        _BUILT[key] = build(name, ControllerContext.for_scenario(sc, sc.reference(), options))
    return _BUILT[key]


def assert_same(batched, single) -> None:
    assert batched.run_id == single.run_id
    for name in STEP_COLUMNS:
        np.testing.assert_allclose(batched.columns[name], single.columns[name], rtol=1e-12, atol=1e-12, err_msg=name)
    for name in ("saturated", "accel_limited"):
        np.testing.assert_array_equal(batched.columns[name], single.columns[name], err_msg=name)
    assert set(batched.diagnostics) == set(single.diagnostics)
    for name, values in single.diagnostics.items():
        np.testing.assert_allclose(batched.diagnostics[name], values, rtol=1e-12, atol=1e-12, err_msg=name)
    for m, value in single.metrics.items():
        if isinstance(value, float) and "time" not in m:
            assert batched.metrics[m] == pytest.approx(value, rel=1e-12, abs=1e-12, nan_ok=True), m


def check(name: str, runs: list[LoadedScenario], options_of) -> None:
    """Batch ``runs`` (controller ``name``, options per run) and compare each with the loop."""
    ctls = [controller(name, r, options_of(i)) for i, r in enumerate(runs)]
    items = [(r, c, r.scenario.reference()) for r, c in zip(runs, ctls)]
    outcomes = simulate_many(items)
    assert [path for _, path in outcomes] == ["batch"] * len(runs)
    for (res, _), (r, c, ref) in zip(outcomes, items):
        assert_same(res, simulate(r, c, ref))


CASES = {
    "kanayama": ({}, {"kx": 1.0, "ky": 20.0, "ktheta": 8.0}, {"signed_damping": True}),
    "samson": ({}, {"zeta": 0.7, "g": 40.0}),
    "lqr": ({},),   # one schedule: python-control computes 301 dlqr gains per build (slow); MPC covers mixed gains
    "mpc": ({}, {"horizon": 6}, {"q": [[1, 0, 0], [0, 10, 0], [0, 0, 0.5]]}, {"feedforward": "paper_eq19"}),
    "fuzzy": ({}, {"engine": "exact"}, {"rulebase": str(ROOT / "rulebases" / "coupled.toml")},
              {"rulebase": str(ROOT / "rulebases" / "correction.toml")}),
}


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("kind", sorted(DISTURBANCES))
def test_batch_equals_loop(name, kind):
    """Each law, each disturbance kind: 8 runs, each its own pose, limits, seed and gains."""
    options = CASES[name]
    runs = variants("paper.toml", 8, DISTURBANCES[kind])
    check(name, runs, lambda i: options[i % len(options)])


@pytest.mark.parametrize("name", ["kanayama", "mpc", "fuzzy"])
@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_other_integrators_and_trajectory(name, integrator):
    runs = variants("figure8.toml", 4, DISTURBANCES["all"])
    runs = [LoadedScenario(r.scenario.model_copy(update={"simulation": r.scenario.simulation.model_copy(
        update={"integrator": integrator})}), r.path, r.sha256) for r in runs]
    check(name, runs, lambda i: {})


def test_what_cannot_be_batched_takes_the_loop_and_says_why():
    run = variants("paper.toml", 1, None)[0]
    assert batch_reason(controller("mpc_qp", run, {})) == "no batched kernel for ConstrainedMPC"
    assert "skfuzzy" in batch_reason(controller("fuzzy", run, {"engine": "skfuzzy"}))
    assert "firing_diagnostics" in batch_reason(controller("fuzzy", run, {"firing_diagnostics": True}))
    ctl = controller("kanayama", run, {})

    class PlugIn(type(ctl)):   # a user's law derived from a built-in one does not inherit its kernel
        name = "plugin"

    plug = PlugIn(ctl.gains)
    assert batch_reason(plug) == "no batched kernel for PlugIn"
    runs = variants("paper.toml", 3, None)
    items = [(r, plug, r.scenario.reference()) for r in runs] + [(r, ctl, r.scenario.reference()) for r in runs]
    assert [p for _, p in simulate_many(items)] == ["loop"] * 3 + ["batch"] * 3
    assert [p for _, p in simulate_many(items, batch=False)] == ["loop"] * 6
