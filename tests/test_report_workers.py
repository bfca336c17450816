"""The cheap live rebuild: slow runs simulated on a forked worker equal the runs a cold build
simulates in one process (and their report on disk equals the cold build's), a run the worker
cannot make shows its own located error; the start-pose study and the stability tables made
while the worker computes are the cold build's; the per-stage times add up; and the faster
table helpers (``wins``, ``winners``, the player's cached run text) equal plain computations."""

from __future__ import annotations

import json
import os

import numpy as np
import pandas as pd
import pytest

from tests.test_report_live import OLD, NEW, _folder, _same_frames

SPEC = """
[report]
name = "workers"
scenarios = ["line.toml"]
figures = ["errors", "stability", "start_poses"]
tables = ["metrics", "timing"]
[[controllers]]
label = "fuzzy_fast"
type = "fuzzy"
rulebase = "rb.toml"
[[controllers]]
label = "fuzzy_skfuzzy"
type = "fuzzy"
rulebase = "rb.toml"
engine = "skfuzzy"
[[controllers]]
type = "kanayama"
[verdict]
controllers = ["fuzzy_fast", "kanayama"]
distances = [0.0, 0.5]
bearings_deg = [0.0, 180.0]
"""


def _spec(tmp_path, text=SPEC):
    folder = _folder(tmp_path)
    (folder / "spec.toml").write_text(text, encoding="utf-8")
    return folder


@pytest.mark.parametrize("preview", [True, False], ids=["serve", "watch"])
def test_slow_runs_on_a_worker_equal_a_cold_build_and_the_report_on_disk_is_the_cold_one(tmp_path, monkeypatch, preview):
    from workbench.report import live as L
    from workbench.report.build import build_report

    monkeypatch.setattr(L, "SLOW_S", 0.0)        # every fresh run that took any time counts as slow: a worker's
    folder = _spec(tmp_path)
    pages = []
    live = L.LiveReport(folder / "spec.toml", folder / "rep", preview=preview, publish=pages.append)
    live.rebuild()
    live.settle(wait=True)
    rb = folder / "rb.toml"
    rb.write_text(rb.read_text().replace(OLD, NEW), encoding="utf-8")
    first = len(pages)
    page = live.rebuild()
    live.settle(wait=True)
    assert page.kind == "report" and (page.on_disk is not None or not preview)
    # the edited rule base's runs (both engines) were simulated by another process
    assert len(live.elsewhere) == 2 and all(pid != os.getpid() for pid in live.elsewhere.values())
    kinds = [p.kind for p in pages[first:]]
    assert kinds == (["preview", "report"] if preview else ["report"])
    stages = dict((n, (w, c)) for n, w, c in page.stages)
    for name in ("spec loaded, runs keyed", "controllers built (lookup tables)", "tables and text",
                 "start-pose study", "stability analysis", "waiting for the runs on workers"):
        assert name in stages, (name, stages)
    assert sum(w for w, _ in stages.values()) <= page.seconds + 1e-6     # exclusive: they add up to at most the page
    build_report(folder / "spec.toml", folder / "cold")
    for name in ("runs.csv", "steps.csv"):
        _same_frames(pd.read_csv(folder / "rep" / name), pd.read_csv(folder / "cold" / name))
    served = json.loads((folder / "rep" / "manifest.json").read_text())["artifacts"]
    cold = json.loads((folder / "cold" / "manifest.json").read_text())["artifacts"]
    assert set(served) == set(cold)
    for name, entry in cold.items():
        if name not in ("results",) and not name.startswith("compute_time"):
            assert served[name]["key"] == entry["key"], name
    for f in ("tables/start_poses_line.csv", "tables/stability_fuzzy_fast_line.csv",
              "tables/stability_run_fuzzy_fast_line.csv", "tables/metrics.csv"):
        assert (folder / "rep" / f).read_bytes() == (folder / "cold" / f).read_bytes(), f


def test_a_run_the_worker_cannot_make_shows_its_own_located_error(tmp_path, monkeypatch):
    """scikit-fuzzy cannot express hedges: the worker's build fails, the warm process repeats it and
    publishes the located error the cold build prints; nothing is swallowed."""
    from workbench.errors import InputError
    from workbench.report import live as L
    from workbench.report.build import build_report

    folder = _spec(tmp_path)
    rb = folder / "rb.toml"
    text = rb.read_text()
    rule = next(line for line in text.splitlines() if line.strip().startswith('if = { range_error = "'))
    hedged = rule.replace('range_error = "', 'range_error = "very ', 1)
    assert hedged != rule
    rb.write_text(text.replace(rule, hedged, 1), encoding="utf-8")
    with pytest.raises(InputError) as cold:
        build_report(folder / "spec.toml", folder / "cold")
    page = L.LiveReport(folder / "spec.toml", folder / "rep", preview=True).rebuild()
    assert page.kind == "error"
    assert page.problems == [str(p) for p in cold.value.problems]
    assert any("rb.toml" in p for p in page.problems)


def _wins_by_merge(table, a, b, column):
    keys = ["distance_m", "bearing_deg", "heading_deg"]
    left = table[table["controller"] == a][keys + [column]].rename(columns={column: "a"})
    right = table[table["controller"] == b][keys + [column]].rename(columns={column: "b"})
    return left.merge(right, on=keys).dropna()


@pytest.mark.parametrize("shuffle", [False, True])
def test_wins_equals_a_merge_of_the_two_controllers_rows(shuffle):
    from workbench.report.verdict import wins

    rng = np.random.default_rng(3)
    poses = [(d, b, 0.0) for d in (0.0, 0.5, 1.0) for b in ((0.0,) if d == 0 else (0.0, 90.0, 180.0))]
    rows = []
    for lab in ("a", "b"):
        for d, b, h in poses:
            rows.append({"controller": lab, "distance_m": d, "bearing_deg": b, "heading_deg": h,
                         "total_error": float(rng.uniform(1, 10))})
    table = pd.DataFrame(rows)
    table.loc[3, "total_error"] = float("nan")
    if shuffle:                                   # the other controller's rows in another order: the general path
        table = pd.concat([table[table["controller"] == "a"], table[table["controller"] == "b"].iloc[::-1]])
    got = wins(table, "a", "b", "total_error")
    want = _wins_by_merge(table, "a", "b", "total_error")
    key = ["distance_m", "bearing_deg", "heading_deg"]
    got_s, want_s = got.sort_values(key).reset_index(drop=True), want.sort_values(key).reset_index(drop=True)
    pd.testing.assert_frame_equal(got_s[key + ["a", "b"]], want_s[key + ["a", "b"]], check_dtype=False)
    assert (got_s["a_lower"] == (want_s["a"] < want_s["b"])).all()
    assert len(got) == len(poses) - 1


def test_winners_equal_the_lowest_value_by_hand_with_ties_and_missing_values():
    from workbench.report.narrative import winners

    runs = pd.DataFrame({"scenario": ["s", "s", "s", "t", "t"], "controller": ["x", "y", "z", "x", "y"],
                         "total_error": [2.0, 1.0, 1.0, float("nan"), 5.0], "iae": [float("nan")] * 3 + [1.0, 2.0],
                         "other": ["u", "v", "w", "u", "v"]})
    got = winners(runs, ["total_error", "iae"], names={"y": "Y"})
    assert got == [{"scenario": "s", "metric": "total_error", "winner": "Y = z", "value": 1.0},
                   {"scenario": "t", "metric": "total_error", "winner": "Y", "value": 5.0},
                   {"scenario": "t", "metric": "iae", "winner": "x", "value": 1.0}]


def test_the_players_cached_run_text_follows_the_data():
    """The same run twice gives the same text; a changed value gives the new value (not a stale cache)."""
    from types import SimpleNamespace

    from workbench.report.player import COLUMNS, player_data

    n = 5
    base = {c: np.linspace(0, 1, n) + i for i, c in enumerate(COLUMNS)}
    steps = pd.DataFrame({"controller": ["c"] * n, "t": np.arange(n) * 0.1, **base})
    robot = SimpleNamespace(axle_length=0.1, wheel_radius=0.02, s_max=0.5, omega_max=10.0)
    one = player_data(steps, {}, robot, [])[1]["runs"]
    assert player_data(steps, {}, robot, [])[1]["runs"] == one
    changed = steps.copy()
    changed.loc[2, "x"] = 42.125
    runs = json.loads(player_data(changed, {}, robot, [])[1]["runs"])
    assert runs[0]["x"] == pytest.approx(list(changed["x"]))
    assert json.loads(one)[0]["x"] == pytest.approx(list(steps["x"]))
