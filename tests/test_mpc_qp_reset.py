"""The constrained MPC (OSQP) is reproducible: a run does not depend on the runs the same
controller made before it. OSQP keeps its iterates and its adapted step size between solves, so
``ConstrainedMPC.reset()`` must set up a fresh solver; before it did, a second run of the same
controller on the same scenario differed from the first (found when sweeps began to reuse
controllers across runs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import workbench

ROOT = Path(__file__).resolve().parents[1]


def test_a_second_run_of_one_constrained_mpc_equals_its_first_and_a_fresh_controllers() -> None:
    sc = workbench.load_scenario(ROOT / "scenarios" / "paper.toml")
    used = workbench.make_controller("mpc_qp", sc)
    first = workbench.simulate(sc, used).to_pandas()
    second = workbench.simulate(sc, used).to_pandas()
    fresh = workbench.simulate(sc, workbench.make_controller("mpc_qp", sc)).to_pandas()
    for column in ("x", "y", "theta", "v", "omega"):
        np.testing.assert_array_equal(second[column].to_numpy(), first[column].to_numpy(), err_msg=column)
        np.testing.assert_array_equal(fresh[column].to_numpy(), first[column].to_numpy(), err_msg=column)
