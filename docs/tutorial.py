# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Tutorial: from a rule base to closed-loop poles
#
# The workbench as a library, objects in and out: load the paper's fuzzy rule base, look at it
# through scikit-fuzzy, evaluate it on a grid, simulate it on the paper's scenario, analyse the
# run with pandas, draw it, get the closed-loop poles from python-control, and compare with the
# LQR (the MPC's horizon → ∞). Open it with `jupytext --to notebook docs/tutorial.py` or run it
# as a script; the test suite executes it (tests/test_notebook.py).

# %%
import control
import numpy as np

import workbench as wb
from workbench.defaults import shipped

PAPER = shipped("scenarios/paper.toml")      # the files shipped with the package (or your project's)
rb = wb.load_rulebase(shipped("rulebases/paper.toml"))
print(rb.name, "inputs:", list(rb.inputs), "outputs:", list(rb.outputs), "rules:", len(rb.rules))

# %% [markdown]
# ## The same system in scikit-fuzzy
# `to_skfuzzy()` builds one `skfuzzy.control.ControlSystem`; its answer at a point is the
# workbench's exact engine's answer.

# %%
from skfuzzy import control as ctrl

system = rb.to_skfuzzy()
sim = ctrl.ControlSystemSimulation(system)
sim.input["range_error"], sim.input["heading_error"] = 0.3, 0.5
sim.compute()
ours = rb.evaluate(range_error=0.3, heading_error=0.5)
print({k: round(float(sim.output[k]), 6) for k in rb.outputs}, {k: round(float(v), 6) for k, v in ours.items()})
assert all(abs(sim.output[k] - ours[k]) < 1e-6 for k in rb.outputs)

# %% [markdown]
# ## Evaluate on a grid (arrays in, arrays out)

# %%
r, h = np.meshgrid(np.linspace(0.0, 1.0, 41), np.linspace(-np.pi, np.pi, 61))
surface = rb.evaluate(range_error=r, heading_error=h)
print("v on the grid:", surface["v"].shape, "min", np.nanmin(surface["v"]), "max", np.nanmax(surface["v"]))

# %% [markdown]
# ## Simulate on the paper's scenario: the rule base object itself is the controller's input

# %%
scenario = wb.load_scenario(PAPER)
fuzzy = wb.simulate(scenario, wb.make_controller("fuzzy", scenario, rulebase=rb))
mpc = wb.simulate(scenario, "mpc")
lqr = wb.simulate(scenario, "lqr")
for res in (fuzzy, mpc, lqr):
    print(f"{res.controller:6s} total error {res.metrics['total_error']:8.3f} m   rms {res.metrics['rms_error']:.4f} m")

# %% [markdown]
# ## pandas: one tidy row per step

# %%
import pandas as pd

steps = pd.concat([res.to_pandas() for res in (fuzzy, mpc, lqr)])
print(steps.groupby("controller", observed=True)[["range_error", "v", "omega"]].agg(["mean", "max"]).round(3))

# %% [markdown]
# ## A figure

# %%
fig = fuzzy.plot()
fig.savefig("tutorial_fuzzy.png", dpi=80)
fig

# %% [markdown]
# ## Closed-loop poles from python-control
# `wb.stability` linearises a controller at every sample; `table.systems[k]` is that sample's
# closed loop e(k+1) = (A − B K) e(k) as a discrete `control.StateSpace`.

# %%
table = wb.stability(scenario, "lqr")
k = 100
loop = table.systems[k]
print(loop)
print("poles at step", k, control.poles(loop), "spectral radius", table.columns["spectral_radius"][k])
print("max spectral radius along the run:", table.summary()["max_spectral_radius"])

# %% [markdown]
# ## The LQR comparison
# The LQR is `control.dlqr` on the same sampled error model and the same Q, R as the MPC: the
# MPC with an infinite horizon and A_r = 0. Its gain at a frozen reference point, from
# python-control directly, gives the same closed-loop poles as the table:

# %%
settings = wb.load_mpc_settings()
q, r_, _ = settings.matrices()
model = wb.sampled_error_model(table.columns["v_ref"][k], table.columns["omega_ref"][k], scenario.scenario.simulation.ts)
K, _, closed_poles = control.dlqr(model.A, model.B, q, r_)
print("dlqr closed-loop poles:", np.sort_complex(closed_poles))
print("table's poles:         ", np.sort_complex(control.poles(loop)))
assert np.allclose(np.sort_complex(closed_poles), np.sort_complex(control.poles(loop)), atol=1e-8)
print(f"total error: fuzzy {fuzzy.metrics['total_error']:.2f} m, MPC {mpc.metrics['total_error']:.2f} m, "
      f"LQR {lqr.metrics['total_error']:.2f} m (paper scenario, start pose of scenarios/paper.toml, default settings)")
