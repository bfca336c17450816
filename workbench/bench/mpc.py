"""Benchmark: the MPC step for h in {4, 8, 16, 32}, side by side with python-control built every
step and with ``control.optimal`` on the same problem; the constrained QP step; the growth
exponent of the closed form in h; the LQR step (its gains precomputed along the reference)
beside the MPC's, and the time of that precomputation: the batched doubling solver of
:mod:`workbench.mpc.riccati` against ``control.dlqr`` at every sample (measured on a sample of
the reference's samples in the same run and scaled).

Every figure is the median over per-step timings (``perf_counter_ns``) of the controller's work
along the paper scenario's reference, the robot held 5 cm / 0.05 rad off the reference so the
feedback is non-trivial. All variants are measured in the same run (the machines are shared).
"""

from __future__ import annotations

import math
import statistics
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from workbench.bench import Figure
from workbench.defaults import shipped

SCENARIO = shipped("scenarios/paper.toml")
HORIZONS = (4, 8, 16, 32)
#: Steps timed with control.optimal per h (it takes ~0.1 s at h = 4 and ~20 s at h = 32).
OPTIMAL_SAMPLES = {4: 6, 8: 4, 16: 2, 32: 1}
OPTIMAL_SAMPLES_QUICK = {4: 2}


def _per_step_median(step: Callable[[int], Any], ks: list[int], passes: int) -> float:
    """Median time [s] of ``step(k)`` over ``passes`` sweeps of ``ks`` (one warm-up sweep)."""
    clock = time.perf_counter_ns
    for k in ks:
        step(k)
    samples = []
    for _ in range(passes):
        for k in ks:
            t0 = clock()
            step(k)
            samples.append(clock() - t0)
    return statistics.median(samples) * 1e-9


def suite(quick: bool) -> list[Figure]:
    """The MPC figures (see the module docstring)."""
    from workbench.controllers import ControllerContext
    from workbench.controllers.lqr import make_lqr
    from workbench.controllers.mpc import make_mpc, make_mpc_qp
    from workbench.mpc.closed_form import decay_powers, horizon_gain
    from workbench.mpc.model import python_control_matrices
    from workbench.mpc.optimal import solve_optimal
    from workbench.scenario import load_scenario
    from workbench.stability import pose_at_error

    sc = load_scenario(SCENARIO).scenario
    ref, ts = sc.reference(), sc.simulation.ts
    n = sc.n_steps
    offset = np.array([0.05, -0.05, 0.05])
    points = [ref.point(k) for k in range(n)]
    poses = [pose_at_error(p, offset) for p in points]
    passes = 1 if quick else 5
    ks_all = list(range(0, n, 3 if quick else 1))
    ks_pc = list(range(0, n, 30 if quick else 10))
    figures: list[Figure] = []
    closed: dict[int, float] = {}
    for h in HORIZONS:
        context = ControllerContext(sc.robot, ts, ref, {"horizon": h})
        mpc, qp = make_mpc(context), make_mpc_qp(context)
        closed[h] = _per_step_median(lambda k: mpc.step(points[k].t, poses[k], points[k]), ks_all, passes)
        q, r, a_r = mpc.settings.matrices()
        f_r = decay_powers(a_r, h)

        def with_python_control(k: int) -> float:
            idx = np.minimum(np.arange(k, k + h), len(ref) - 1)
            a, b = python_control_matrices(ref.v[idx], ref.omega[idx], ts, "euler")
            return float((horizon_gain(a, b, q, r, f_r)[:2] @ offset)[0])

        built = _per_step_median(with_python_control, ks_pc, 1)
        qp.reset()
        qp_time = _per_step_median(lambda k: qp.step(points[k].t, poses[k], points[k]), ks_all, passes)
        target = "<= 50 µs" if h == 4 else ""
        figures += [
            Figure(f"mpc_step_closed_form_h{h}", closed[h] * 1e6, "µs", target, closed[h] <= 50e-6 if h == 4 else None,
                   f"median over {len(ks_all) * passes} steps of the paper reference"),
            Figure(f"mpc_step_python_control_h{h}", built * 1e6, "µs", "", None,
                   f"h sample_system calls per step, same closed form; {built / closed[h]:.0f}x the fast path"),
            Figure(f"mpc_qp_step_h{h}", qp_time * 1e6, "µs", "", None, "OSQP, warm-started, constraints of Eqs. 9–10 inside"),
        ]
        samples = OPTIMAL_SAMPLES_QUICK.get(h, 0) if quick else OPTIMAL_SAMPLES[h]
        if samples:
            ks_opt = ks_pc[::max(1, len(ks_pc) // samples)][:samples]

            def with_optimal(k: int) -> float:
                a, b = mpc.model(k)
                return float(solve_optimal(a, b, q, r, a_r, offset, ts, ftol=1e-10)[0, 0])

            opt_time = _per_step_median(with_optimal, ks_opt, 1)
            figures.append(Figure(f"mpc_step_control_optimal_h{h}", opt_time * 1e3, "ms", "", None,
                                  f"control.optimal.solve_ocp (SLSQP) on the same problem, median of {len(ks_opt)} step(s); "
                                  f"{opt_time / closed[h]:.0f}x the closed form"))
    context = ControllerContext(sc.robot, ts, ref, {})
    t0 = time.perf_counter()
    lqr = make_lqr(context)
    build_s = time.perf_counter() - t0
    dlqr_s = _dlqr_schedule_time(ref, ts, lqr, 8 if quick else 40)
    lqr_step = _per_step_median(lambda k: lqr.step(points[k].t, poses[k], points[k]), ks_all, passes)
    figures += [
        Figure("lqr_step", lqr_step * 1e6, "µs", "", None,
               f"median over {len(ks_all) * passes} steps, same reference and offset; {closed[4] / lqr_step:.2f}x faster "
               f"than the MPC closed form at h = 4, {closed[HORIZONS[-1]] / lqr_step:.1f}x at h = {HORIZONS[-1]}"),
        Figure("lqr_gain_schedule_build", build_s * 1e3, "ms", "", None,
               f"the gains at each of the {len(ref)} reference samples (batched doubling DARE), once per run; "
               f"control.dlqr at every sample: {dlqr_s * 1e3:.0f} ms ({dlqr_s / build_s:.0f}x)"),
    ]
    hs = np.array(HORIZONS, dtype=float)
    exponent = float(np.polyfit(np.log(hs), np.log([closed[h] for h in HORIZONS]), 1)[0])
    figures.append(Figure("mpc_closed_form_h_exponent", exponent, "1", "<= 2 (no worse than quadratic)", exponent <= 2.0,
                          "slope of log(step time) against log(h), h = 4 … 32; "
                          + ", ".join(f"h={h}: {closed[h] * 1e6:.1f} µs" for h in HORIZONS)))
    if not all(math.isfinite(f.value) for f in figures):
        raise RuntimeError("a benchmark figure is not finite")
    return figures


def _dlqr_schedule_time(ref: Any, ts: float, lqr: Any, samples: int) -> float:
    """``control.dlqr`` at ``samples`` of the reference's samples, scaled to all of them [s]."""
    import control

    from workbench.mpc.discrete import DISCRETISATIONS

    ks = np.linspace(0, len(ref.v) - 1, samples).astype(int)
    a, b = DISCRETISATIONS[lqr.settings.discretisation](ref.v[ks], ref.omega[ks], ts)
    q, r, _ = lqr.settings.matrices()
    t0 = time.perf_counter()
    for k in range(samples):
        control.dlqr(a[k], b[k], q, r)
    return (time.perf_counter() - t0) / samples * len(ref.v)
