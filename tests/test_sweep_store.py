"""The sweep store on its own (``workbench.sweep.store``): what ``guard`` refuses and how it says so,
what ``open`` repairs (each count in its note, the files after it), ``append`` and ``sweep.json``.

One real sweep (two kanayama runs of 0.5 s at Ts = 0.1 s: steps k = 0 … 5, six rows each) is made
once; each test works on a copy of its folder through the :class:`Store` of the same plan, so the
expected files and counts are worked out by hand from that folder, not from the store."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import ROOT
from workbench.errors import InputError
from workbench.manifest import library_versions
from workbench.sweep.engine import run_sweep
from workbench.sweep.plan import plan
from workbench.sweep.spec import read_spec
from workbench.sweep.store import Store, _cut_partial_line, _expected_steps, load_runs, read_manifest, run_columns

SPEC = f"""
scenario = "{ROOT / 'scenarios' / 'paper.toml'}"
controllers = ["kanayama"]
seed = 1
[set]
"scenario.simulation.duration" = 0.5
[[axes]]
location = "controllers.kanayama.kx"
values = [1.0, 2.0]
"""
STEPS = 6     # round(0.5 / 0.1) + 1


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """(spec path, csv folder) of one finished sweep, made once for the module."""
    tmp = tmp_path_factory.mktemp("store")
    spec = tmp / "store.toml"
    spec.write_text(SPEC, encoding="utf-8")
    result = run_sweep(spec, tmp / "csv", workers=1, processes=False, command="made")   # in-process: no cluster
    assert result.ok == 2
    return spec, tmp / "csv"


@pytest.fixture
def folder(made, tmp_path):
    """A fresh copy of the finished csv sweep and the Store of its plan."""
    spec, src = made
    out = tmp_path / "out"
    shutil.copytree(src, out)
    return out, Store(out, plan(read_spec(spec)))


def lines(path: Path) -> list[str]:
    return path.read_text(encoding="utf-8").splitlines(keepends=True)


def refusal(store: Store, force: bool = False) -> str:
    with pytest.raises(InputError) as info:
        store.guard(force)
    assert len(info.value.problems) == 1
    return str(info.value.problems[0])


# ---- guard: read only, one located line --------------------------------------------------------

def test_guard_accepts_an_empty_folder_its_own_results_and_anything_with_force(folder, tmp_path):
    out, store = folder
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    store.guard(False)                                   # its own results: resumable
    Store(tmp_path / "new", store.plan).guard(False)     # a folder that does not exist yet
    (out / "sweep.json").unlink()
    store.guard(True)                                    # force: no look inside
    assert not (tmp_path / "new").exists()
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == {
        k: v for k, v in before.items() if k != "sweep.json"}


def test_guard_refuses_results_without_sweep_json(folder):
    out, store = folder
    (out / "sweep.json").unlink()
    assert refusal(store) == (f"argument --out: '{out}' holds results (runs.csv, steps.csv) not made by a sweep; "
                              "choose another folder or pass --force to replace them")


def test_guard_refuses_a_folder_holding_only_a_steps_folder(folder):
    out, store = folder
    for name in ("runs.csv", "steps.csv", "sweep.json"):
        (out / name).unlink()
    (out / "steps").mkdir()
    assert "holds results (steps) not made by a sweep" in refusal(store)


def test_guard_refuses_another_spec_and_another_format(folder):
    out, store = folder
    m = json.loads((out / "sweep.json").read_text(encoding="utf-8"))
    key = m["spec_key"]
    (out / "sweep.json").write_text(json.dumps({**m, "spec_key": "0123456789abcdef0123"}), encoding="utf-8")
    assert refusal(store) == (f"argument --out: '{out}' holds results of a different spec ({m['spec']}, key "
                              "0123456789ab, format csv); choose another folder or pass --force to replace them")
    (out / "sweep.json").write_text(json.dumps({**m, "format": "parquet"}), encoding="utf-8")
    assert f"({m['spec']}, key {key[:12]}, format parquet)" in refusal(store)
    (out / "sweep.json").write_text(json.dumps({"spec_key": key}), encoding="utf-8")   # no format: csv
    store.guard(False)
    (out / "sweep.json").write_text(json.dumps({"format": "csv"}), encoding="utf-8")  # no key: another spec
    assert "a different spec (?, key None, format csv)" in refusal(store)


def test_guard_refuses_a_csv_folder_for_a_parquet_store(folder):
    pytest.importorskip("pyarrow")
    out, store = folder
    assert "format csv)" in refusal(Store(out, store.plan, fmt="parquet"))


def test_guard_refuses_symbolic_links_among_its_files(folder, tmp_path):
    out, store = folder
    target = tmp_path / "elsewhere.csv"
    shutil.move(out / "steps.csv", target)
    (out / "steps.csv").symlink_to(target)
    assert refusal(store) == (f"{out / 'steps.csv'}: is a symbolic link, not a file this sweep wrote; "
                              "remove it or pass --force")
    (out / "steps.csv").unlink()
    (out / "steps.csv").symlink_to(tmp_path / "missing")           # dangling: still refused
    assert "is a symbolic link" in refusal(store)


def test_guard_refuses_a_runs_header_of_other_columns(folder):
    out, store = folder
    text = lines(out / "runs.csv")
    (out / "runs.csv").write_text(text[0].replace("run_id", "id", 1) + "".join(text[1:]), encoding="utf-8")
    assert refusal(store) == (f"{out / 'runs.csv'}: line 1: header differs from this sweep's columns; "
                              "pass --force to start again")
    (out / "runs.csv").write_text("", encoding="utf-8")              # no header at all: resumable (rewritten)
    store.guard(False)


@pytest.mark.parametrize("text,where,what", [
    ("{\n  \"spec_key\": ", "line 2, column 15", "not valid JSON (Expecting value)"),
    ("[1, 2]", "", "must hold a JSON object, not list"),
])
def test_a_damaged_sweep_json_is_one_located_line(folder, text, where, what):
    out, store = folder
    (out / "sweep.json").write_text(text, encoding="utf-8")
    said = refusal(store)
    assert said.startswith(f"{out / 'sweep.json'}: {where + ': ' if where else ''}{what}")
    assert "remove the folder or pass --force" in said


def test_a_sweep_json_that_is_not_utf8_is_located(folder):
    out, store = folder
    (out / "sweep.json").write_bytes(b'{"a": "\xff"}')
    with pytest.raises(InputError, match=r"not UTF-8 text \(byte 7\)"):
        read_manifest(out)


# ---- open: repairs, each counted in its note -----------------------------------------------------

def test_open_on_a_finished_folder_changes_nothing_and_returns_every_run(folder):
    out, store = folder
    runs, steps = (out / "runs.csv").read_bytes(), (out / "steps.csv").read_bytes()
    ids = set(pd.read_csv(out / "runs.csv", dtype={"run_id": str})["run_id"])
    assert store.open(False, "again") == ids and len(ids) == 2
    assert store.notes == []
    assert ((out / "runs.csv").read_bytes(), (out / "steps.csv").read_bytes()) == (runs, steps)
    assert json.loads((out / "sweep.json").read_text(encoding="utf-8"))["command"] == "again"


def test_open_repairs_runs_csv_and_counts_what_it_removed(folder):
    out, store = folder
    header, first, second = lines(out / "runs.csv")
    rid = first.split(",")[0]
    bad_id = "XYZ" + first[3:]
    bad_status = first.replace(",ok,", ",lost,", 1)
    short = ",".join(first.split(",")[:5]) + "\n"
    (out / "runs.csv").write_text(header + first + first + bad_id + bad_status + short + second + second[:30],
                                  encoding="utf-8")
    done = store.open(False, "c")
    assert done == {rid, second.split(",")[0]}
    assert store.notes == [f"note: repaired {out / 'runs.csv'}: removed 1 partial last line, 1 duplicate rows, "
                           "3 malformed rows"]
    assert lines(out / "runs.csv") == [header, first, second]


def test_retry_failed_removes_failed_rows_so_they_run_again(folder):
    out, store = folder
    header, first, second = lines(out / "runs.csv")
    failed = second.replace(",ok,", ",failed,", 1)
    (out / "runs.csv").write_text(header + first + failed, encoding="utf-8")
    kept = Store(out, store.plan).open(False, "c", retry_failed=False)
    assert kept == {first.split(",")[0], second.split(",")[0]}       # a failed run counts as done …
    done = store.open(False, "c", retry_failed=True)
    assert done == {first.split(",")[0]}                             # … unless retried
    assert store.notes == [f"note: repaired {out / 'runs.csv'}: removed 1 failed runs (--retry-failed)"]
    assert lines(out / "runs.csv") == [header, first]


def test_open_repairs_steps_and_reruns_incomplete_blocks(folder):
    out, store = folder
    header, first, second = lines(out / "runs.csv")
    a, b = first.split(",")[0], second.split(",")[0]
    s_head, *s_rows = lines(out / "steps.csv")
    assert len(s_rows) == 2 * STEPS
    block_a = [r for r in s_rows if r.startswith(a)]
    block_b = [r for r in s_rows if r.startswith(b)]
    orphan = ["00000000deadbeef" + r[16:] for r in block_a[:2]]
    cells = block_a[0].split(",")
    malformed = [",".join(cells[:3] + ["x"] + cells[4:]),       # step not a number
                 block_a[0].replace(a, "nothex", 1),             # not a run id
                 ",".join(cells[:4]) + "\n"]                     # too few columns
    beyond = ",".join(cells[:3] + [str(STEPS)] + cells[4:])   # k = 6 of a 6-row run
    text = s_head + "".join(block_a) + block_a[1] + "".join(orphan) + "".join(malformed) + beyond + "".join(block_b[:-1])
    (out / "steps.csv").write_text(text + block_b[-1][:10], encoding="utf-8")   # b lost its last row: incomplete
    done = store.open(False, "c")
    assert done == {a}
    assert store.notes == [f"note: repaired {out / 'steps.csv'}: removed 1 partial last line, 1 duplicate step rows, "
                          "4 malformed step rows, 2 step rows of runs without a runs.csv row, "
                          "1 incomplete step blocks (those runs run again)"]
    assert lines(out / "steps.csv") == [s_head, *block_a]
    assert lines(out / "runs.csv") == [header, first]                 # b's row goes, so b runs again


def test_steps_csv_gone_makes_the_ok_runs_run_again(folder):
    out, store = folder
    header, first, second = lines(out / "runs.csv")
    failed = second.replace(",ok,", ",failed,", 1)
    (out / "runs.csv").write_text(header + first + failed, encoding="utf-8")
    (out / "steps.csv").unlink()
    assert store.open(False, "c") == {failed.split(",")[0]}          # the failed run has no steps to lose
    assert lines(out / "steps.csv") == [",".join(store.steps_columns) + "\n"]
    assert lines(out / "runs.csv") == [header, failed]


def test_a_steps_header_of_other_columns_reruns_every_ok_run(folder):
    out, store = folder
    header, first, second = lines(out / "runs.csv")
    s_head, *s_rows = lines(out / "steps.csv")
    (out / "steps.csv").write_text(s_head.replace("step", "k", 1) + "".join(s_rows), encoding="utf-8")
    assert store.open(False, "c") == set()
    assert lines(out / "steps.csv") == [s_head]
    assert lines(out / "runs.csv") == [header]
    assert any("2 incomplete step blocks" in n for n in store.notes)


def test_a_run_whose_step_count_is_unknown_runs_again(folder):
    out, store = folder
    header, first, second = lines(out / "runs.csv")
    cols = header.rstrip("\n").split(",")
    row = next(csv.reader([second]))
    row[cols.index("ts")] = "0"
    with open(out / "runs.csv", "w", encoding="utf-8", newline="") as fh:
        fh.write(header + first)
        csv.writer(fh, lineterminator="\n").writerow(row)
    assert store.open(False, "c") == {first.split(",")[0]}
    s_rows = lines(out / "steps.csv")[1:]
    assert len(s_rows) == STEPS and all(r.startswith(first.split(",")[0]) for r in s_rows)


def test_open_without_a_runs_csv_writes_both_headers(folder):
    out, store = folder
    (out / "runs.csv").unlink()
    (out / "steps.csv").unlink()
    assert store.open(False, "c") == set()
    assert lines(out / "runs.csv") == [",".join(store.columns) + "\n"]
    assert lines(out / "steps.csv") == [",".join(store.steps_columns) + "\n"]


def test_force_replaces_only_the_files_the_sweep_owns(folder):
    out, store = folder
    (out / "runs").mkdir()
    (out / "runs" / "part-1-000001.parquet").write_bytes(b"x")
    (out / "steps").symlink_to(out / "runs")
    (out / "mine.txt").write_text("kept", encoding="utf-8")
    assert store.open(True, "c") == set()
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt", "runs.csv", "steps.csv", "sweep.json"]
    assert len(lines(out / "runs.csv")) == 1 and len(lines(out / "steps.csv")) == 1


# ---- append, sweep.json, columns ----------------------------------------------------------------

def test_append_writes_steps_first_then_rows_with_the_rest_in_params(folder, monkeypatch):
    out, store = folder
    store.open(True, "c")
    row = {c: "" for c in store.columns}
    row.update(run_id="0123456789abcdef", controller="kanayama", scenario="paper", status="ok", gain_b=2.5, a_first=1)
    steps = {c: [0.0, 0.1] for c in store.steps_columns}
    order: list[str] = []
    real = Store._append_csv
    monkeypatch.setattr(Store, "_append_csv", staticmethod(lambda p, df: (order.append(p.name), real(p, df))))
    store.append([{"row": row, "steps": steps}, {"row": {**row, "run_id": "fedcba9876543210"}, "steps": None}])
    store.append([])
    assert order == ["steps.csv", "runs.csv"]
    runs = pd.read_csv(out / "runs.csv", dtype={"run_id": str}, keep_default_na=False)
    assert runs["run_id"].tolist() == ["0123456789abcdef", "fedcba9876543210"]
    assert runs["params"].tolist() == ['{"a_first": 1, "gain_b": 2.5}'] * 2       # sorted keys
    assert list(runs.columns) == store.columns
    steps_back = pd.read_csv(out / "steps.csv", dtype={"run_id": str})
    assert steps_back["run_id"].tolist() == ["0123456789abcdef"] * 2
    assert steps_back["controller"].tolist() == ["kanayama"] * 2 and steps_back["scenario"].tolist() == ["paper"] * 2
    assert steps_back["t"].tolist() == [0.0, 0.1]


def test_append_writes_no_steps_when_the_spec_records_none(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC.replace("seed = 1", "seed = 1\nrecord_steps = false"), encoding="utf-8")
    store = Store(tmp_path / "out", plan(read_spec(spec)))
    assert store.open(False, "c") == set()
    assert not (tmp_path / "out" / "steps.csv").exists()
    row = {c: "" for c in store.columns}
    row.update(run_id="0123456789abcdef", status="ok", controller="kanayama", scenario="paper")
    store.append([{"row": row, "steps": {c: [0.0] for c in store.steps_columns}}])
    assert not (tmp_path / "out" / "steps.csv").exists()
    assert len(lines(tmp_path / "out" / "runs.csv")) == 2


def test_an_append_that_fails_says_the_next_run_repairs_it(folder, monkeypatch):
    out, store = folder
    (out / "runs.csv").unlink()
    (out / "runs.csv").mkdir()                # opening it for appending fails
    row = {c: "" for c in store.columns}
    row.update(run_id="0123456789abcdef", status="ok")
    with pytest.raises(OSError) as info:
        store.append([{"row": row}])
    assert "(while appending; the next run cuts the partial row off and resumes)" in str(info.value)
    assert info.value.filename == str(out / "runs.csv")


def test_sweep_json_holds_the_plan_and_the_columns(folder, made):
    out, store = folder
    store.write_manifest("workbench sweep x", 1)
    m = read_manifest(out)
    spec = read_spec(made[0])
    assert m["tasks"] == 1 and m["command"] == "workbench sweep x" and m["format"] == "csv"
    assert m["name"] == spec.spec.name and m["description"] == spec.spec.description and m["notes"] == spec.spec.notes
    assert m["columns"] == store.columns and m["controllers"] == ["kanayama"]
    assert m["axes"] == [{"column": spec.spec.axes[0].column, "location": "controllers.kanayama.kx", "random": None}]
    assert m["report"] == spec.spec.report.model_dump(mode="json") and m["samples"] == spec.spec.samples
    assert m["versions"] == library_versions() and m["seed"] == 1
    assert (out / "sweep.json").read_text(encoding="utf-8").endswith("}\n")


def test_run_columns_are_the_fixed_columns_then_params_then_versions(folder):
    _, store = folder
    cols = run_columns(store.plan)
    assert cols[:5] == ["run_id", "controller", "scenario", "status", "error"]
    versions = [f"version_{k}" for k in library_versions()]
    assert cols[-len(versions):] == versions and cols[-len(versions) - 1] == "params"
    assert len(cols) == len(set(cols))


def test_load_runs_reads_ids_as_text(folder):
    out, _ = folder
    runs = load_runs(out, "csv")
    assert len(runs) == 2 and all(isinstance(r, str) and len(r) == 16 for r in runs["run_id"])


# ---- the helpers, by hand ------------------------------------------------------------------------

def test_cut_partial_line(tmp_path):
    p = tmp_path / "f"
    for text, after, cut in [("", "", False), ("a\n", "a\n", False), ("a\nb", "a\n", True),
                             ("abc", "", True), ("a\n" + "x" * (3 << 20), "a\n", True)]:
        p.write_text(text, encoding="utf-8")
        assert _cut_partial_line(p) is cut
        assert p.read_text(encoding="utf-8") == after


@pytest.mark.parametrize("row,n", [
    ({"duration": "0.5", "ts": "0.1"}, 6), ({"duration": "3", "ts": "0.1"}, 31), ({"duration": "0.26", "ts": "0.1"}, 4),
    ({"duration": "0.24", "ts": "0.1"}, 3), ({"duration": "1", "ts": "0"}, None), ({"duration": "x", "ts": "1"}, None),
    ({"ts": "1"}, None), ({"duration": "inf", "ts": "1"}, None),
])
def test_expected_steps(row, n):
    assert _expected_steps(row) == n


# ---- Parquet parts -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def made_parquet(made):
    pytest.importorskip("pyarrow")
    spec, csv_out = made
    out = csv_out.parent / "parquet"
    assert run_sweep(spec, out, workers=1, processes=False, fmt="parquet").ok == 2
    return spec, out


@pytest.fixture
def pq(made_parquet, tmp_path):
    spec, src = made_parquet
    out = tmp_path / "pq"
    shutil.copytree(src, out)
    return out, Store(out, plan(read_spec(spec)), fmt="parquet")


def parts(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.parquet"))


def read_all(folder: Path) -> pd.DataFrame:
    return pd.concat([pd.read_parquet(p) for p in parts(folder)], ignore_index=True)


def test_parquet_open_on_a_finished_folder_changes_nothing(pq):
    out, store = pq
    before = {p: p.read_bytes() for p in parts(out / "runs") + parts(out / "steps")}
    ids = set(read_all(out / "runs")["run_id"])
    assert store.open(False, "c") == ids and len(ids) == 2 and store.notes == []
    assert {p: p.read_bytes() for p in parts(out / "runs") + parts(out / "steps")} == before
    assert len(load_runs(out, "parquet")) == 2


def test_parquet_open_drops_duplicate_runs_and_retries_failed_ones(pq):
    out, store = pq
    runs = read_all(out / "runs")
    copy = runs.copy()
    copy.loc[1, "status"] = "failed"                      # the second copy is the one dropped
    copy.to_parquet(out / "runs" / "part-1-000009.parquet", index=False)
    runs.iloc[[1]].assign(status="failed").to_parquet(out / "runs" / "part-0-000001.parquet", index=False)
    done = store.open(False, "c", retry_failed=True)
    # part-0 sorts first: run 1 is "failed" there and its two later copies are duplicates
    assert done == {runs["run_id"][0]}
    assert store.notes == [f"note: repaired {out / 'runs'}: removed 3 duplicate rows, 1 failed runs (--retry-failed)",
                           f"note: repaired {out / 'steps'}: removed {STEPS} duplicate or orphan step rows"]
    after = read_all(out / "runs")
    assert after["run_id"].tolist() == [runs["run_id"][0]] and len(parts(out / "runs")) == 1
    assert set(read_all(out / "steps")["run_id"]) == {runs["run_id"][0]}


def test_parquet_open_keeps_the_first_copy_of_a_step_block_and_drops_orphans(pq):
    out, store = pq
    steps = read_all(out / "steps")
    first = steps["run_id"].iloc[0]
    extra = pd.concat([steps[steps["run_id"] == first], steps[steps["run_id"] == first].assign(run_id="00000000deadbeef")])
    extra.to_parquet(out / "steps" / "part-9-000001.parquet", index=False)
    untouched = {p: p.read_bytes() for p in parts(out / "steps") if p.name != "part-9-000001.parquet"}
    assert len(store.open(False, "c")) == 2
    assert store.notes == [f"note: repaired {out / 'steps'}: removed {2 * STEPS} duplicate or orphan step rows"]
    after = read_all(out / "steps")
    assert len(after) == 2 * STEPS and not after.duplicated(["run_id", "step"]).any()
    assert all(p.read_bytes() == b for p, b in untouched.items())    # parts that need no change stay as they are
    assert not (out / "steps" / "part-9-000001.parquet").exists()


def test_parquet_open_without_runs_removes_every_step_row(pq):
    out, store = pq
    shutil.rmtree(out / "runs")
    old = parts(out / "steps")
    assert store.open(False, "c") == set()
    assert store.notes == [f"note: repaired {out / 'steps'}: removed {2 * STEPS} orphan step rows"]
    new = parts(out / "steps")            # each part replaced by an empty one, then removed
    assert len(new) == len(old) and not set(new) & set(old) and len(read_all(out / "steps")) == 0


def test_a_damaged_parquet_part_is_located_by_guard_and_open(pq):
    out, store = pq
    bad = out / "runs" / "part-5-000001.parquet"
    bad.write_bytes(b"PAR1 not really")
    said = refusal(store)
    assert said.startswith(f"{bad}: cannot be read as Parquet (")
    assert said.endswith("remove it (its runs run again) or pass --force to start again")
    with pytest.raises(InputError, match="cannot be read as Parquet"):
        store.open(False, "c")


def test_only_part_files_count_as_parts(pq):
    out, store = pq
    (out / "runs" / "notes.parquet").write_bytes(b"x")            # not part-<token>-<n>.parquet: ignored
    (out / "runs" / "part-1-2.parquet.tmp").write_bytes(b"x")
    assert len(store.open(False, "c")) == 2


def test_parquet_append_writes_new_parts_steps_first(pq, monkeypatch):
    out, store = pq
    store.open(True, "c")
    row = {c: None for c in store.columns}
    row.update(run_id="0123456789abcdef", controller="kanayama", scenario="paper", status="ok", extra=3)
    written: list[str] = []
    real = Store._write_part
    monkeypatch.setattr(Store, "_write_part", lambda self, f, df: (written.append(f.name), real(self, f, df)))
    store.append([{"row": row, "steps": {c: [0.0, 0.1, 0.2] for c in store.steps_columns}}])
    assert written == []                    # Parquet rows wait for a part (bounded by rows, runs and time)
    store.flush()
    assert written == ["steps", "runs"]
    (runs_part,), (steps_part,) = parts(out / "runs"), parts(out / "steps")
    assert runs_part.name == f"part-{store._token}-000002.parquet" and steps_part.name.endswith("-000001.parquet")
    runs = pd.read_parquet(runs_part)
    assert runs["run_id"].tolist() == ["0123456789abcdef"] and runs["params"].tolist() == ['{"extra": 3}']
    assert pd.read_parquet(steps_part)["run_id"].tolist() == ["0123456789abcdef"] * 3


def test_load_runs_keeps_ids_and_errors_as_text(folder):
    out, _ = folder
    header, first, second = lines(out / "runs.csv")
    digits = "0123456789012345" + first[16:]                  # an id of digits only keeps its leading zero
    (out / "runs.csv").write_text(header + digits + second, encoding="utf-8")
    runs = load_runs(out, "csv")
    assert runs["run_id"].tolist() == ["0123456789012345", second.split(",")[0]]
    assert runs["error"].dtype == "string" and runs["error"].isna().all()     # empty, yet text, not float NaN


def test_load_runs_of_parquet_parts_is_one_frame_with_a_fresh_index(pq):
    out, _ = pq
    df = read_all(out / "runs")
    for p in parts(out / "runs"):
        p.unlink()
    df.iloc[[0]].to_parquet(out / "runs" / "part-1-000001.parquet", index=False)   # one row per part: index 0 each
    df.iloc[[1]].to_parquet(out / "runs" / "part-1-000002.parquet", index=False)
    runs = load_runs(out, "parquet")
    assert runs.index.tolist() == [0, 1] and runs["run_id"].tolist() == df["run_id"].tolist()
    shutil.rmtree(out / "runs")
    assert load_runs(out, "parquet").empty


def test_repaired_files_keep_unix_line_ends(folder):
    out, store = folder
    header, first, second = lines(out / "runs.csv")
    (out / "runs.csv").write_text(header + first + first + second, encoding="utf-8")
    s_head, *s_rows = lines(out / "steps.csv")
    (out / "steps.csv").write_text(s_head + "".join(s_rows) + s_rows[0], encoding="utf-8")
    store.open(False, "c")
    assert b"\r" not in (out / "runs.csv").read_bytes() and b"\r" not in (out / "steps.csv").read_bytes()
    assert (out / "runs.csv").read_bytes().count(b"\n") == 3
