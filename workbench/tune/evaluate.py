"""Evaluations of a tuning study: many parameter sets × many runs at once, on the sweep engine.

:func:`evaluate` takes every candidate of a batch (controller options and the texts of the files
it reads) and every case of a run set (a scenario with its start pose and disturbance) and
returns the metrics of each pair in one array. The runs are sweep tasks
(:class:`workbench.sweep.plan.Task`) executed by :func:`workbench.sweep.worker.run_chunk`, one
chunk per candidate, so the runs of one candidate from different start poses are stepped
together in lockstep wherever the controller can be batched (:mod:`workbench.batch`: Kanayama,
Samson, LQR, the closed-form MPC, both fuzzy engines that can; the others take the one-run
loop). :class:`Pool` keeps one local Dask cluster (or a client of ``--scheduler``) for the
whole study.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from workbench.errors import InputError, Problem
from workbench.scenario import Scenario, load_scenario
from workbench.sweep import locations as loc
from workbench.sweep.engine import close_cluster, local_cluster
from workbench.sweep.plan import Task, run_id
from workbench.sweep.scheduler import connect
from workbench.sweep.worker import run_chunk
from workbench.trajectory import sample
from workbench.tune.spec import RunSet


@dataclass(frozen=True)
class Case:
    """One run of a run set: the scenario data (start pose and disturbance in place) and labels."""

    scenario: dict[str, Any]
    scenario_path: str
    scenario_sha256: str
    label: str          # scenario name
    start: int          # index of the start pose within its scenario
    disturbance: int    # index into the run set's disturbances


@dataclass(frozen=True)
class Candidate:
    """One parameter set: the controller's options and the texts of the files it reads."""

    options: dict[str, Any]
    files: dict[str, str]


def start_poses(runs: RunSet, ref_start: tuple[float, float, float], base_pose: list[float], seed: int) -> list[list[float]]:
    """The start poses of a run set about the reference start (x_r0, y_r0, θ_r0): the scenario's
    own (``base_start``), the explicit ``poses``, then ``starts`` random ones, uniform in area
    within ``radius`` [m] and in heading within ± ``heading`` [rad] of θ_r0, from ``seed``.

    Examples
    --------
    >>> poses = start_poses(RunSet(starts=200, radius=1.5), (0.0, 0.0, 0.0), [1.0, 0.0, 0.0], 7)
    >>> len(poses), poses[0], max(math.hypot(p[0], p[1]) for p in poses) <= 1.5
    (201, [1.0, 0.0, 0.0], True)
    """
    out = [list(map(float, base_pose))] if runs.base_start else []
    out += [list(map(float, p)) for p in runs.poses]
    rng = np.random.default_rng(seed)
    for _ in range(runs.starts):
        d = runs.radius * math.sqrt(float(rng.uniform()))
        b = float(rng.uniform(-math.pi, math.pi))
        h = float(rng.uniform(-runs.heading, runs.heading))
        out.append(loc.place_start(list(base_pose), ref_start, d, b, h))
    return out


def make_cases(runs: RunSet, scenarios: Sequence[Path], seed: int, source: str, table: str) -> list[Case]:
    """Every case of ``runs`` over ``scenarios``; a disturbance that does not validate is located
    at ``<table>.disturbances[i]`` of ``source``."""
    cases: list[Case] = []
    problems: list[Problem] = []
    for si, path in enumerate(scenarios):
        loaded = load_scenario(path)
        base = loaded.scenario.model_dump(mode="json")
        ref = sample(loaded.scenario.trajectory, loaded.scenario.simulation.ts, 1, lookahead=0)
        ref_start = (float(ref.x[0]), float(ref.y[0]), float(ref.theta[0]))
        pose_seed = int(np.random.SeedSequence([seed if runs.seed is None else runs.seed, si]).generate_state(1)[0])
        poses = start_poses(runs, ref_start, loaded.scenario.initial.pose, pose_seed)
        for di, dist in enumerate(runs.disturbances):
            for k, pose in enumerate(poses):
                data = dict(base, initial=dict(base["initial"], pose=pose))
                if dist:
                    dseed = int(np.random.SeedSequence([seed, si, di, k]).generate_state(1)[0])
                    data["disturbance"] = {"seed": dseed, **dist}
                else:
                    data["disturbance"] = None
                try:
                    sc = Scenario.model_validate(data)
                except ValueError as exc:
                    problems.append(Problem(source, f"{table}.disturbances[{di}]" if dist else f"{table}",
                                            f"scenario {path.name}, start {k}: {str(exc).splitlines()[0]} "
                                            f"({' '.join(str(exc).split())[:300]})"))
                    break
                cases.append(Case(sc.model_dump(mode="json"), str(path), loaded.sha256, loaded.name, k, di))
    if problems:
        raise InputError(list(dict.fromkeys(problems)))
    if not cases:
        raise InputError(Problem(source, table, "the run set is empty"))
    return cases


class Pool:
    """Where evaluations run for a whole study: a local Dask cluster (``workers`` > 1, the
    default one per core), an existing scheduler (``scheduler``), or this process (``workers=1``)."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None, connect_timeout: float = 5.0):
        import os

        if workers is not None and workers < 1:
            raise InputError(Problem("argument --workers", "", f"must be >= 1, got {workers}"))
        self.client: Any = None
        self.cluster: Any = None
        self.workers = workers or (os.cpu_count() or 1)
        self.mode = "in-process"
        if scheduler:
            self.client = connect(scheduler, connect_timeout)
            self.workers = len(self.client.scheduler_info().get("workers", {}))
            if not self.workers:
                self.close()
                raise InputError(Problem("argument --scheduler", "", f"the Dask scheduler at '{scheduler}' has no workers"))
            self.mode = f"scheduler {scheduler}"
        elif self.workers > 1:
            self.cluster, self.client = local_cluster(self.workers)
            self.mode = f"local cluster ({self.workers} processes)"

    def run(self, chunks: list[list[Task]], batch: bool = True) -> list[list[dict[str, Any]]]:
        """Outcomes of every chunk, in order (``batch=False``: every run in the one-run loop).

        The chunks are sent as one task per worker (chunk i to worker i mod workers), so that a
        worker steps the runs of all its candidates in one lockstep batch: the cost of a step is
        mostly per step, not per run (:mod:`workbench.batch`)."""
        lanes = [list(range(w, len(chunks), self.workers)) for w in range(min(self.workers, len(chunks)))]
        merged = [[task for i in lane for task in chunks[i]] for lane in lanes]
        if self.client is None:
            done = [run_chunk(c, False, batch) for c in merged]
        else:
            futures = self.client.map(run_chunk, merged, [False] * len(merged), [batch] * len(merged), pure=False)
            done = list(self.client.gather(futures))
        out: list[list[dict[str, Any]]] = [[] for _ in chunks]
        for lane, outcomes in zip(lanes, done):
            at = 0
            for i in lane:
                out[i] = outcomes[at:at + len(chunks[i])]
                at += len(chunks[i])
        return out

    def close(self) -> None:
        """Close the client and the local cluster (its scratch folder removed with it)."""
        try:
            if self.client is not None:
                self.client.close()
        finally:
            if self.cluster is not None:
                close_cluster(self.cluster)
            self.client = self.cluster = None

    def __enter__(self) -> "Pool":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def candidate_options(controller: str, options: dict[str, Any]) -> dict[str, Any]:
    """``options`` marked as a tuning candidate's where the controller type offers it (option
    ``candidate``: the runs are not published, so what only a published run records — the fuzzy
    engine's table error bounds and its disk cache — is skipped)."""
    from workbench.controllers.registry import get

    fields = getattr(get(controller).options, "model_fields", {})
    return {**options, "candidate": True} if "candidate" in fields else dict(options)


def tasks_for(controller: str, candidates: Sequence[Candidate], cases: Sequence[Case], candidate: bool = False
              ) -> list[list[Task]]:
    """One chunk of sweep tasks per candidate, one task per case (deterministic run ids);
    ``candidate``: runs of the objective only (:func:`candidate_options`)."""
    chunks = []
    for ci, cand in enumerate(candidates):
        chunk = []
        options = candidate_options(controller, cand.options) if candidate else cand.options
        for k, case in enumerate(cases):
            rid = run_id(case.scenario, controller, options, cand.files)
            chunk.append(Task(rid, ci, k, controller, case.scenario, options, cand.files,
                              {}, case.scenario_path, case.scenario_sha256))
        chunks.append(chunk)
    return chunks


@dataclass
class Evaluation:
    """Metrics of candidates × cases: ``values[c, k, m]`` of metric ``metrics[m]`` (NaN where a run
    failed, with its reason in ``errors[c]``), the rows as the sweep engine wrote them."""

    metrics: list[str]
    values: np.ndarray
    errors: list[str]
    rows: list[list[dict[str, Any]]]


def evaluate(controller: str, candidates: Sequence[Candidate], cases: Sequence[Case], metrics: Sequence[str],
             pool: Pool, batch: bool = True) -> Evaluation:
    """Run every candidate on every case (see the module docstring) as tuning candidates (their
    runs only score the objective: :func:`candidate_options`); ``batch=False`` runs each run in
    the one-run loop (the reference the tuning benchmark compares with)."""
    outcomes = pool.run(tasks_for(controller, candidates, cases, candidate=True), batch)
    values = np.full((len(candidates), len(cases), len(metrics)), np.nan)
    errors = [""] * len(candidates)
    rows = []
    for ci, chunk in enumerate(outcomes):
        rows.append([o["row"] for o in chunk])
        for k, o in enumerate(chunk):
            row = o["row"]
            if row["status"] != "ok":
                errors[ci] = errors[ci] or f"run {k}: {row['error']}"
                continue
            values[ci, k] = [float(row.get(m, math.nan)) for m in metrics]
    return Evaluation(list(metrics), values, errors, rows)


def aggregate(per_run: np.ndarray, how: str, quantile: float) -> float:
    """The objective of one evaluation from its runs' scores: mean, a quantile or the worst case.

    Examples
    --------
    >>> aggregate(np.array([1.0, 2.0, 3.0, 10.0]), "mean", 0.9), aggregate(np.array([1.0, 2.0, 3.0, 10.0]), "max", 0.9)
    (4.0, 10.0)
    >>> aggregate(np.array([1.0, 2.0, 3.0, 4.0, 5.0]), "quantile", 0.5)
    3.0
    """
    if how == "mean":
        return float(np.mean(per_run))
    if how == "max":
        return float(np.max(per_run))
    return float(np.quantile(per_run, quantile))


def scores(evaluation: Evaluation, weights: dict[str, float]) -> np.ndarray:
    """Per-run weighted scores Σ w_m · metric_m, shape (candidates, cases)."""
    w = np.array([weights[m] for m in evaluation.metrics])
    return np.asarray(evaluation.values @ w)


def describe_case(case: Case) -> dict[str, Any]:
    """A CSV-ready description of a case."""
    sc = case.scenario
    return {"scenario": case.label, "start": case.start, "disturbance": case.disturbance,
            "x0": sc["initial"]["pose"][0], "y0": sc["initial"]["pose"][1], "theta0": sc["initial"]["pose"][2],
            "disturbance_table": json.dumps(sc.get("disturbance"), sort_keys=True) if sc.get("disturbance") else ""}
