"""The fast engine's error bound is measured when first read, equals the bound measured from scratch
with SciPy's interpolation, is recorded in every published run's params, and is skipped (with the
disk cache) for tuning candidates, whose runs only score the objective."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from workbench.controllers import ControllerContext, factory
from workbench.fuzzy import cache, engines
from workbench.fuzzy.fast import BOUND_FACTOR, bound_points, build_table
from workbench.fuzzy.inference import compile_systems, values_and_activations
from workbench.fuzzy.io import load
from workbench.manifest import run_meta
from workbench.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def fresh(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(folder))
    engines._FAST.clear()
    engines._TABLES.clear()
    yield folder
    engines._FAST.clear()
    engines._TABLES.clear()


def scratch_bound(system, table) -> float:
    """The bound from scratch: SciPy's linear interpolation of the table's values against the exact
    evaluator at the documented bound points, times 4/3."""
    axes = [np.linspace(u[0], u[-1], n) for u, n in zip(system.in_universe, table.size)]
    points = bound_points(axes)
    grid = np.asarray(table.values).reshape(table.size)
    approx = RegularGridInterpolator(axes, grid)(np.column_stack(points))
    exact = values_and_activations(system, points)[0]
    ok = np.isfinite(exact) & np.isfinite(approx)
    return BOUND_FACTOR * float(np.max(np.abs(exact[ok] - approx[ok]), initial=0.0))


@pytest.mark.parametrize("name", ["paper.toml", "coupled.toml"])
def test_the_bound_is_measured_when_first_read_and_equals_one_measured_from_scratch(name: str) -> None:
    for system in compile_systems(load(ROOT / "rulebases" / name)):
        table = build_table(system, 4)
        if table is None:
            continue
        assert table.bound is None                       # building did not measure it
        first = table.error_bound
        assert table.bound == first and table.error_bound == first > 0
        assert first == pytest.approx(scratch_bound(system, table), rel=1e-9, abs=1e-10)   # interpolation rounding


def paper_controller(options: dict):
    loaded = load_scenario(ROOT / "scenarios" / "paper.toml")
    sc = loaded.scenario
    ctx = ControllerContext.for_scenario(sc, sc.reference(), {"rulebase": str(ROOT / "rulebases" / "paper.toml"),
                                                              **options})
    return loaded, factory("fuzzy")(ctx)


def test_a_published_run_records_every_bound_and_a_candidate_neither_measures_nor_stores(fresh: Path) -> None:
    loaded, candidate = paper_controller({"candidate": True})
    assert not any(k.startswith("table_error_bound") for k in candidate.params)
    assert all(t is None or t.bound is None for t in candidate.engine.tables)     # never measured
    assert not (fresh / "tables").exists() or not any((fresh / "tables").iterdir())
    loaded, published = paper_controller({})
    meta = run_meta(loaded, published)
    systems = compile_systems(load(ROOT / "rulebases" / "paper.toml"))
    for system, table in zip(systems, published.engine.tables):
        want = scratch_bound(system, table)
        assert meta[f"param_table_error_bound_{system.output}"] == pytest.approx(want, rel=1e-9, abs=1e-10)
    assert len(list((fresh / "tables").iterdir())) == 1


def test_a_table_stored_before_its_bound_was_read_measures_it_when_read_back(fresh: Path) -> None:
    rb = load(ROOT / "rulebases" / "paper.toml")
    systems = compile_systems(rb)
    tables = [build_table(s, rb.inference.lookup_refinement) for s in systems]
    cache.store(rb, tables)                              # bounds not read: stored as not measured
    back = cache.load(rb, compile_systems(rb))
    assert back is not None and all(t is not None and t.bound is None for t in back)
    for table, fresh_table in zip(back, tables):
        assert table is not None and fresh_table is not None
        assert table.error_bound == fresh_table.error_bound
    cache.store(rb, tables)                              # now measured: stored and read back as they are
    again = cache.load(rb, compile_systems(rb))
    assert again is not None and [t.bound for t in again] == [t.bound for t in tables]


def test_the_spot_checks_of_a_steep_table_accept_its_own_values_every_time(fresh: Path) -> None:
    """The spot checks evaluate at the points the table was built at: paper.toml's omega table (slope
    ~15 rad/s per rad) was rejected at about one read in five when they were checked at lo + i · step,
    an ulp away (2.4e-12 apart in the output, over the 1e-12 tolerance)."""
    rb = load(ROOT / "rulebases" / "paper.toml")
    systems = compile_systems(rb)
    cache.store(rb, [build_table(s, rb.inference.lookup_refinement) for s in systems])
    assert all(cache.load(rb, systems) is not None for _ in range(25))
