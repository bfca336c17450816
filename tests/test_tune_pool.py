"""The tuning pool: a worker's candidates are stepped in one lockstep batch and split back to the
right candidate, equal bit for bit to evaluating each candidate alone; closing the pool's local
cluster removes its scratch folder (sweep.engine.close_cluster, not the bare cluster.close())."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest

from workbench.sweep import scratch
from workbench.tune.evaluate import Pool, evaluate
from workbench.tune.study import prepare

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def candidates(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", "off")
    setup = prepare(ROOT / "tuning" / "paper_fuzzy.toml")
    rng = np.random.default_rng(7)
    cands = [setup.candidate({d.name: float(rng.uniform(d.low, d.high)) for d in setup.space.dimensions})
             for _ in range(3)]
    return setup, cands


def test_candidates_merged_per_worker_equal_each_candidate_alone(candidates) -> None:
    setup, cands = candidates
    cases = setup.training[:3]
    with Pool(1) as pool:
        alone = [evaluate("fuzzy", [c], cases, ["total_error", "max_error"], pool) for c in cands]
        pool.workers = 2                    # two lanes in this process: candidates 0 and 2 share one batch
        merged = evaluate("fuzzy", cands, cases, ["total_error", "max_error"], pool)
    np.testing.assert_array_equal(merged.values, np.concatenate([a.values for a in alone]))
    assert [[r["point"] for r in rows] for rows in merged.rows] == [[i] * len(cases) for i in range(3)]
    assert all(r["path"] == "batch" for rows in merged.rows for r in rows)
    # the objective's runs are tuning candidates: no table bound measured, none recorded
    assert not any(k.startswith("param_table_error_bound") for rows in merged.rows for r in rows for k in r)


def test_closing_the_pool_removes_its_cluster_scratch_folder() -> None:
    before = set(Path(tempfile.gettempdir()).glob(scratch.PREFIX + "*"))
    with Pool(2) as pool:
        made = set(Path(tempfile.gettempdir()).glob(scratch.PREFIX + "*")) - before
        assert len(made) == 1 and pool.cluster is not None
    assert not any(p.exists() for p in made)
