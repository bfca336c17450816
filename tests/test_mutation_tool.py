"""tools/mutation.py keeps every module's result when runs on the same tag finish together.

Two helpers' runs wrote back the summary each had read at its start, so the later one erased the
earlier one's modules (h12d lost its lqr and mpc_discrete entries that way)."""
from __future__ import annotations

import importlib.util
import json
import multiprocessing

from tests.conftest import ROOT

_spec = importlib.util.spec_from_file_location("mutation_tool", ROOT / "tools" / "mutation.py")
mutation = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mutation)


def _write_many(path, prefix, count):
    for i in range(count):
        mutation.save_entry(path, f"{prefix}{i}", {"killed": i})


def test_an_entry_is_added_to_what_the_file_holds_now(tmp_path):
    path = tmp_path / "summary.json"
    path.write_text(json.dumps({"kinematics": {"killed": 7}}))
    got = mutation.save_entry(path, "limits", {"killed": 3})
    assert got == json.loads(path.read_text()) == {"kinematics": {"killed": 7}, "limits": {"killed": 3}}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json", "summary.lock"]   # no temporary left


def test_two_processes_writing_at_once_lose_nothing(tmp_path):
    path = tmp_path / "summary.json"
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_write_many, args=(path, p, 25)) for p in ("a", "b")]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
    assert [p.exitcode for p in procs] == [0, 0]
    assert json.loads(path.read_text()) == {f"{p}{i}": {"killed": i} for p in "ab" for i in range(25)}


# --- counting: timeouts, re-runs by name --------------------------------------------------------

def test_a_timeout_is_not_a_kill_until_it_repeats():
    # the tool tests every timeout again and writes "killed" for a repeated one; a bare timeout
    # (never re-tested) is not counted as killed
    killed, survived, other, count, total = mutation.tally({"m.a": "killed", "m.b": "timeout", "m.c": "survived"})
    assert (killed, survived, other, count, total) == (["m.a"], ["m.c"], ["m.b"], 1, 3)


def test_a_re_run_by_name_replaces_only_the_re_tested_results():
    previous = {"total": 5, "killed": 3, "killed_names": ["m.a", "m.b", "m.c"], "survived": ["m.d"],
                "other": {"m.e": "suspicious"}}
    # m.b was a false kill (a timeout under load): re-tested, it survives; m.d is now killed
    killed, survived, other, count, total = mutation.tally({"m.b": "survived", "m.d": "killed"}, previous)
    assert killed == ["m.a", "m.c", "m.d"] and survived == ["m.b"] and other == ["m.e"]
    assert (count, total) == (3, 5)


def test_a_run_without_names_carries_its_killed_count():
    previous = {"total": 10, "killed": 8, "survived": ["m.x", "m.y"]}
    killed, survived, _, count, total = mutation.tally({"m.x": "killed", "m.y": "survived"}, previous)
    assert (killed, survived, count, total) == (["m.x"], ["m.y"], 9, 10)


def test_names_select_any_mutant_of_the_same_source_by_glob():
    previous = {"source_sha256": "s", "killed_names": ["w.f__mutmut_1", "w.g__mutmut_2"], "survived": ["w.f__mutmut_3"],
                "other": {"w.h__mutmut_4": "timeout"}}
    assert mutation.rerunnable(previous, "s", ["*f__mutmut_*"]) == ["w.f__mutmut_1", "w.f__mutmut_3"]
    assert mutation.rerunnable(previous, "s") == ["w.f__mutmut_3", "w.h__mutmut_4"]      # survivors and unfinished
    assert mutation.rerunnable(previous, "other source", ["*"]) is None


def test_nothing_to_re_test_runs_no_mutant(tmp_path, monkeypatch, capsys):
    # `mutmut run` with no names runs every mutant: a glob that matches nothing (or a run with no
    # survivor) must stop before mutmut starts, keeping the earlier entry
    previous = {"source_sha256": None, "killed_names": ["w.f__mutmut_1"], "survived": [], "total": 1, "killed": 1}
    (tmp_path / "src.py").write_text("x = 1\n")
    monkeypatch.setattr(mutation, "prepare", lambda *a: ["tests/t.py"])
    monkeypatch.setattr(mutation, "mutmut", lambda *a, **k: (_ for _ in ()).throw(AssertionError("mutmut started")))
    import hashlib
    work = tmp_path / "m"
    (work).mkdir()
    (work / "src.py").write_text("x = 1\n")
    previous["source_sha256"] = hashlib.sha256(b"x = 1\n").hexdigest()
    spec = {"source": "src.py", "tests": []}
    assert mutation.run_module("m", spec, {}, None, tmp_path, 1, True, previous, ["*g__mutmut_*"]) == previous
    assert mutation.run_module("m", spec, {}, None, tmp_path, 1, True, previous) == previous
    assert "matches *g__mutmut_*" in capsys.readouterr().out
