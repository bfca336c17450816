"""Benchmark: the 301-step paper scenario with the Kanayama law (loop time, imports excluded)."""

from __future__ import annotations

from pathlib import Path

from workbench.defaults import shipped
from workbench.bench import Figure, median_time

SCENARIO = shipped("scenarios/paper.toml")


def suite(quick: bool) -> list[Figure]:
    from workbench.controllers import ControllerContext, build
    from workbench.scenario import load_scenario
    from workbench.simulate import simulate

    loaded = load_scenario(SCENARIO)
    sc = loaded.scenario
    ref = sc.reference()
    ctl = build("kanayama", ControllerContext(sc.robot, sc.simulation.ts, ref))
    seconds = median_time(lambda: simulate(loaded, ctl, ref), repeats=5 if quick else 21, warmup=2)
    return [Figure("sim_paper_kanayama_301_steps", seconds * 1e3, "ms", "<= 20 ms", seconds <= 0.020,
                   f"median of {5 if quick else 21} runs, reference sampled once, metrics included")]
