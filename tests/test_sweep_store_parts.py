"""The sweep store's files checked against the readers of pandas and pyarrow, on folders made here
by the store's own writer from hand-made outcomes (no simulation, no Dask: a Store of a two-run
plan, rows and step blocks written out below), so each test takes milliseconds and the expected
content is what the test itself put in.

- Parquet parts: rows sorted by run id whatever order the runs arrived in, row groups of
  ROW_GROUP_ROWS rows (pyarrow's own metadata), no index column;
- load_runs: only the asked columns, run ids read as text (an id of digits keeps its zeros);
- a damaged part: the message names pyarrow's own exception type and text;
- a repaired steps.csv keeps every row it keeps field for field as Python's csv reader reads the
  file, a quoted field holding a comma and a quote included."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from tests.test_sweep_store import SPEC
from workbench.errors import InputError
from workbench.results import STEP_COLUMNS
from workbench.sweep.plan import plan
from workbench.sweep.spec import read_spec
from workbench.sweep.store import ROW_GROUP_ROWS, Store, load_runs, run_columns

IDS = ["00000000000000a7", "0123456789012345", "ffffffffffff0001"]   # one of digits only, with a leading 0


@pytest.fixture
def make(tmp_path):
    """make(fmt) → a Store of the spec's plan over a fresh empty folder, opened."""
    spec = tmp_path / "store.toml"
    spec.write_text(SPEC, encoding="utf-8")
    the_plan = plan(read_spec(spec))
    count = iter(range(100))

    def store(fmt: str = "csv") -> Store:
        s = Store(tmp_path / f"out{next(count)}", the_plan, fmt)
        s.guard(False)
        s.open(False, "test")
        return s

    return store


def outcome(store: Store, run_id: str, n: int = 6) -> dict:
    """One ok run: its runs row (every column filled) and a block of n steps k = 0 … n−1."""
    row = {c: "" for c in store.columns}
    row.update({"run_id": run_id, "controller": "kanayama", "scenario": "paper", "status": "ok",
                "ts": 0.1, "duration": round(0.1 * (n - 1), 10), "total_error": 1.5})
    steps = {c: np.zeros(n) for c in STEP_COLUMNS if c not in ("run_id", "controller", "scenario")}
    steps["step"] = np.arange(n)
    steps["t"] = 0.1 * np.arange(n)
    steps["x"] = np.arange(n) + int(run_id[-1], 16) / 16     # tells the runs apart
    return {"row": row, "steps": steps}


def test_parquet_parts_are_sorted_by_run_id_whatever_order_the_runs_came_in(make):
    store = make("parquet")
    store.append([outcome(store, IDS[2]), outcome(store, IDS[0])])
    store.append([outcome(store, IDS[1])])
    store.flush()
    (runs_part,) = sorted((store.out / "runs").glob("*.parquet"))
    runs = pq.read_table(runs_part)
    assert runs.column("run_id").to_pylist() == sorted(IDS)
    assert "__index_level_0__" not in runs.column_names and runs.column_names == store.columns
    steps = pd.concat([pq.read_table(p).to_pandas() for p in sorted((store.out / "steps").glob("*.parquet"))])
    assert list(zip(steps["run_id"], steps["step"])) == [(r, k) for r in sorted(IDS) for k in range(6)]


def test_a_part_of_more_rows_than_a_row_group_is_split_into_row_groups_of_that_size(make):
    store = make("parquet")
    n = 2 * ROW_GROUP_ROWS + 5
    store.append([outcome(store, IDS[0], n)])
    store.flush()
    (part,) = (store.out / "steps").glob("*.parquet")
    meta = pq.ParquetFile(part).metadata
    assert meta.num_rows == n and meta.num_row_groups == math.ceil(n / ROW_GROUP_ROWS) == 3
    assert [meta.row_group(i).num_rows for i in range(3)] == [ROW_GROUP_ROWS, ROW_GROUP_ROWS, 5]


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_load_runs_reads_only_the_asked_columns_and_run_ids_as_text(make, fmt):
    store = make(fmt)
    store.append([outcome(store, r) for r in IDS])
    store.flush()
    got = load_runs(store.out, fmt, ["run_id", "total_error"])
    assert list(got.columns) == ["run_id", "total_error"]
    assert sorted(got["run_id"]) == sorted(IDS) and got["total_error"].tolist() == [1.5] * 3
    everything = load_runs(store.out, fmt)
    assert list(everything.columns) == store.columns and sorted(everything["run_id"]) == sorted(IDS)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_run_ids_of_digits_only_stay_text_with_their_leading_zeros(make, fmt):
    store = make(fmt)
    digits = ["0000000000000007", "0123456789012345"]
    store.append([outcome(store, r) for r in digits])
    store.flush()
    if fmt == "csv":                                         # what pandas makes of the file left to itself
        assert sorted(pd.read_csv(store.out / "runs.csv")["run_id"]) == [7, 123456789012345]
    assert sorted(load_runs(store.out, fmt)["run_id"]) == digits
    assert sorted(load_runs(store.out, fmt, ["run_id"])["run_id"]) == digits


def test_a_damaged_parquet_part_names_pyarrows_own_error(make):
    store = make("parquet")
    store.append([outcome(store, IDS[0])])
    store.flush()
    (part,) = (store.out / "runs").glob("*.parquet")
    part.write_bytes(part.read_bytes()[:-12] + b"\0" * 12)  # the footer's length and magic gone
    with pytest.raises(Exception) as own:
        pd.read_parquet(part, columns=["run_id"])
    with pytest.raises(InputError) as info:
        Store(store.out, store.plan, "parquet").guard(False)
    assert [str(p) for p in info.value.problems] == [
        f"{part}: cannot be read as Parquet ({type(own.value).__name__}: {own.value}); "
        "remove it (its runs run again) or pass --force to start again"]


def test_a_repaired_steps_file_keeps_its_rows_field_for_field(make):
    """Two runs; the second's block loses its last line (it runs again), so steps.csv is rewritten.
    The first run's rows stay exactly as csv reads them, a quoted comma and quote included."""
    store = make("csv")
    store.append([outcome(store, IDS[0]), outcome(store, IDS[1])])
    steps = store.out / "steps.csv"
    lines = steps.read_text(encoding="utf-8").split("\n")
    first = lines[1].split(",")
    first[2] = '"pa,""per"'                       # scenario of the first run's k = 0 row, as a quoted field
    lines[1] = ",".join(first)
    del lines[12]                                # the second run's k = 5 row
    steps.write_bytes("\n".join(lines).encode("utf-8"))
    with open(steps, newline="", encoding="utf-8") as fh:
        before = list(csv.reader(fh))
    again = Store(store.out, store.plan, "csv")
    done = again.open(False, "test")
    assert done == {IDS[0]}
    with open(steps, newline="", encoding="utf-8") as fh:
        after = list(csv.reader(fh))
    assert after == [before[0], *(r for r in before[1:] if r[0] == IDS[0])]
    assert after[1][2] == 'pa,"per' and len(after) == 7
    assert json.loads((store.out / "sweep.json").read_text(encoding="utf-8"))["format"] == "csv"
    assert run_columns(store.plan) == store.columns


def test_runs_parts_that_hold_a_run_twice_are_rewritten_with_it_once(make):
    """Duplicates alone (no --retry-failed) are enough to rewrite the runs parts."""
    store = make("parquet")
    for _ in range(2):                           # the same run in two flushes: two parts hold it
        store.append([outcome(store, IDS[0])])
        store.flush()
    store.append([outcome(store, IDS[1])])
    store.flush()
    again = Store(store.out, store.plan, "parquet")
    assert again.open(False, "test") == {IDS[0], IDS[1]}
    ids = [r for p in sorted((store.out / "runs").glob("*.parquet")) for r in pq.read_table(p).column("run_id").to_pylist()]
    assert sorted(ids) == [IDS[0], IDS[1]]
    assert f"note: repaired {store.out / 'runs'}: removed 1 duplicate rows" in again.notes


def test_orphan_step_rows_of_every_part_are_counted(make):
    """Two steps parts of six rows each and no runs part left: all twelve rows go, and the note
    counts them all."""
    store = make("parquet")
    for r in IDS[:2]:
        store.append([outcome(store, r)])
        store.flush()
    for p in (store.out / "runs").glob("*.parquet"):
        p.unlink()
    assert len(list((store.out / "steps").glob("*.parquet"))) == 2
    again = Store(store.out, store.plan, "parquet")
    assert again.open(False, "test") == set()
    assert again.notes == [f"note: repaired {store.out / 'steps'}: removed 12 orphan step rows"]
    left = [pq.read_table(p).num_rows for p in (store.out / "steps").glob("*.parquet")]
    assert sum(left) == 0


def failed(store: Store, run_id: str) -> dict:
    o = outcome(store, run_id)
    o["row"].update({"status": "failed", "error": "ValueError: made up"})
    return {"row": o["row"], "steps": None}


def test_a_failed_parquet_run_stays_done_unless_retried_and_the_note_counts_the_failed_ones(make):
    store = make("parquet")
    store.append([outcome(store, IDS[0]), outcome(store, IDS[1]), failed(store, IDS[2])])
    store.flush()
    keep = Store(store.out, store.plan, "parquet")
    assert keep.open(False, "test") == set(IDS) and keep.notes == []      # failed runs are finished runs
    assert len(load_runs(store.out, "parquet")) == 3
    retry = Store(store.out, store.plan, "parquet")
    assert retry.open(False, "test", retry_failed=True) == {IDS[0], IDS[1]}
    assert retry.notes == [f"note: repaired {store.out / 'runs'}: removed 1 failed runs (--retry-failed)"]
    assert sorted(load_runs(store.out, "parquet")["run_id"]) == IDS[:2]


def test_a_sweep_recording_every_second_step_keeps_its_complete_blocks(make, tmp_path):
    """steps = "every 2": a run of six samples (k = 0 … 5) records k = 0, 2, 4; that block is complete."""
    first = make("csv")
    store = Store(tmp_path / "every2", first.plan, "csv", every=2)
    store.guard(False)
    store.open(False, "test")
    block = outcome(store, IDS[0])
    block["steps"] = {c: v[::2] for c, v in block["steps"].items()}
    assert block["steps"]["step"].tolist() == [0, 2, 4]
    store.append([block])
    again = Store(store.out, store.plan, "csv", every=2)
    assert again.open(False, "test") == {IDS[0]} and again.notes == []


def test_a_steps_file_cut_inside_its_header_runs_every_run_again(make):
    """An append interrupted inside the header line leaves no complete line: cutting it leaves an
    empty file, whose ok runs have no steps (both run again) and which gets its header back."""
    store = make("csv")
    store.append([outcome(store, IDS[0]), outcome(store, IDS[1])])
    steps = store.out / "steps.csv"
    steps.write_bytes(b"run_id,contr")
    again = Store(store.out, store.plan, "csv")
    assert again.open(False, "test") == set()
    assert steps.read_text(encoding="utf-8") == ",".join(STEP_COLUMNS) + "\n"
    assert again.notes[-1] == (f"note: repaired {steps}: removed 1 partial last line, "
                               "2 incomplete step blocks (those runs run again)")


def test_the_manifest_records_each_documented_key_in_a_stable_layout(make):
    """sweep.json (docs/sweeps.md): every key with the value the sweep had, sorted and indented by
    two so that the manifests of two sweeps compare line by line."""
    from workbench.manifest import library_versions, platform_info

    store = make("parquet")
    store.write_manifest("workbench sweep store.toml", 2)
    text = (store.out / "sweep.json").read_text(encoding="utf-8")
    data = json.loads(text)
    assert text == json.dumps(data, indent=2, sort_keys=True) + "\n"
    spec = store.plan.spec
    assert data["format"] == "parquet" and data["tasks"] == 2 and data["command"] == "workbench sweep store.toml"
    assert data["spec"] == str(spec.path) and data["spec_sha256"] == spec.sha256 and data["spec_key"] == store.plan.key
    assert data["platform"] == json.loads(json.dumps(platform_info()))
    assert data["versions"] == json.loads(json.dumps(library_versions()))
    assert data["report"] == json.loads(json.dumps(spec.spec.report.model_dump(mode="json")))
    assert data["columns"] == store.columns and data["samples"] == spec.spec.samples
