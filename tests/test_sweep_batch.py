"""Batched simulation agrees with the one-run loop, run by run and column by column."""

import numpy as np
import pytest

from tests.conftest import ROOT
from workbench.controllers import ControllerContext, build
from workbench.scenario import LoadedScenario, load_scenario
from workbench.simulate import simulate
from workbench.sweep.batch import can_batch, simulate_batch


def _starts(n, seed=5):
    rng = np.random.default_rng(seed)
    return [[1.1 + rng.uniform(-1, 1), 1.6 + rng.uniform(-1, 1), rng.uniform(-3, 3)] for _ in range(n)]


@pytest.mark.parametrize("scenario,options", [("paper.toml", {}), ("figure8.toml", {"kx": 1.0, "ky": 20.0}),
                                              ("paper.toml", {"signed_damping": True})])
def test_batched_runs_equal_single_runs(scenario, options):
    base = load_scenario(ROOT / "scenarios" / scenario)
    sc = base.scenario
    ref = sc.reference()
    ctl = build("kanayama", ControllerContext(sc.robot, sc.simulation.ts, ref, options))
    runs = [LoadedScenario(sc.model_copy(update={"initial": sc.initial.model_copy(update={"pose": p})}), base.path, base.sha256)
            for p in _starts(12)]
    assert all(can_batch(r, ctl) for r in runs)
    batched = simulate_batch(runs, ctl, ref)
    for run, b in zip(runs, batched):
        one = simulate(run, ctl, ref)
        assert b.run_id == one.run_id
        for name in ("x", "y", "theta", "v_cmd", "omega_cmd", "v", "omega", "wheel_speed_right", "e1", "e2", "e3"):
            np.testing.assert_allclose(b.columns[name], one.columns[name], rtol=0, atol=1e-12, err_msg=name)
        for name in ("saturated", "accel_limited"):
            np.testing.assert_array_equal(b.columns[name], one.columns[name])
        for m in ("total_error", "rms_error", "settling_time", "limited_share"):
            assert b.metrics[m] == pytest.approx(one.metrics[m], rel=1e-12, abs=1e-12, nan_ok=True)


def test_disturbed_runs_and_other_laws_take_the_one_run_loop():
    """Each active disturbance, another law or another integrator sends a run to simulate(); an
    inactive [disturbance] table (all zeros) does not."""
    from workbench.disturbance import Disturbance

    base = load_scenario(ROOT / "scenarios" / "paper.toml")
    sc = base.scenario
    ref = sc.reference()
    kan = build("kanayama", ControllerContext(sc.robot, sc.simulation.ts, ref))
    sam = build("samson", ControllerContext(sc.robot, sc.simulation.ts, ref))

    def with_(**update):
        return LoadedScenario(sc.model_copy(update=update), None, "")

    assert sc.disturbance is None and can_batch(base, kan) and not can_batch(base, sam)
    assert can_batch(with_(disturbance=Disturbance()), kan)
    for dist in (Disturbance(pose_noise=[0.01, 0.0, 0.0]), Disturbance(wheel_gain=[1.0, 0.97]),
                 Disturbance(slip=0.1), Disturbance(delay=1)):
        assert dist.is_active() and not can_batch(with_(disturbance=dist), kan), dist
    euler = sc.simulation.model_copy(update={"integrator": "euler"})
    assert not can_batch(with_(simulation=euler), kan)


def test_a_sweep_chunk_gives_the_same_rows_batched_or_not(tmp_path):
    from workbench.sweep.plan import plan
    from workbench.sweep.spec import read_spec
    from workbench.sweep.worker import run_chunk

    spec = tmp_path / "s.toml"
    spec.write_text(f'scenario = "{ROOT / "scenarios" / "paper.toml"}"\ncontrollers = ["kanayama", "samson"]\n'
                    'samples = 6\n[[axes]]\nlocation = "start.distance"\nrandom = "uniform"\nlow = 0.0\nhigh = 1.5\n')
    tasks = plan(read_spec(spec)).tasks
    a, b = run_chunk(tasks, True, batch=True), run_chunk(tasks, True, batch=False)
    assert [o["row"]["run_id"] for o in a] == [t.run_id for t in tasks] == [o["row"]["run_id"] for o in b]
    for x, y in zip(a, b):
        assert x["row"]["total_error"] == pytest.approx(y["row"]["total_error"], rel=1e-12)
        np.testing.assert_allclose(x["steps"]["x"], y["steps"]["x"], rtol=0, atol=1e-12)
