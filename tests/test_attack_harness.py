"""A fast subset of the attack harness (``tools/attack.py``), and the harness's own judgement.

The full attack is a command (``python tools/attack.py``, minutes; docs/limits.md, "Attack
re-run"). Here a few of its quick cases run as they do there: a subprocess each, in a folder of
its own, with a canary folder that hostile names point at. Each must be refused cleanly or
accepted, write nothing outside its output folder and leave no damaged output (the slower
reproducers of the defects it found are in tests/test_attack_fixes.py). The classifier itself is
checked on outcomes whose class is known by construction, so a harness that called everything
"refused" would fail here.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "tools"))

import attack  # noqa: E402
import attack_cases  # noqa: E402

FAST = [
    "names-fis-nul",                    # NUL in a .fis name
    "files-scenario-fifo",              # a FIFO as a scenario
    "files-rulebase-devzero",           # /dev/zero as a rule base
    "files-enc-check-utf16",            # UTF-16 text
    "files-deep-array-5000",            # deep TOML nesting
    "files-many-keys",                  # 60 000 unknown keys (defect found: quadratic, fixed)
    "values-run-speeds-huge",           # wheel speeds 1e308
    "values-eval-sigma-huge",           # gaussmf sigma 1e308 (defect found: OverflowError, fixed)
    "csv-run-header-only",              # CSV with a header only (defect found: numpy warning, fixed)
    "csv-run-long-field",               # a 131 073-character CSV field
    "grid-count-1e12",                  # a sweep grid of 10^12 points
    "grid-scheduler-addr-tcp:__aaaaaaaaaa",  # an unresolvable host name (defect found: traceback, fixed)
    "cli-sweep-workers-huge",           # --workers 100000 (defect found: unbounded processes, fixed)
    "fis-convert-to-existing-dir",      # convert onto a folder
]


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    r = tmp_path_factory.mktemp("attack")
    attack.prepare(r)
    return r


@pytest.fixture(scope="module")
def cases():
    return {c.id: c for c in attack_cases.all_cases(10)}


def test_the_full_attack_has_the_issues_size(cases):
    groups = [c.group for c in cases.values()]
    assert sum(g not in ("grade", "kill", "race") for g in groups) >= 220
    assert groups.count("grade") >= 26
    assert groups.count("kill") + groups.count("race") >= 27
    assert len(set(cases)) == len(cases)


@pytest.mark.parametrize("case_id", FAST)
def test_attack_case(case_id, root, cases):
    r = attack.run_case(root, cases[case_id], keep=False)
    assert r["class"] in ("ok", "refused"), (r["class"], r["notes"], r["stderr"][-800:])
    assert not r["outside"], r["outside"]
    assert not r["lost"], r["lost"]
    assert not r["unexpected"], r["unexpected"]


def _case(**kw):
    return attack.Case("x", "g", [], **kw)


@pytest.mark.parametrize("rc,err,hung,expected", [
    (2, "error: in/x.toml: name: must not be empty\n", False, "refused"),
    (2, "Error: No such option: --frobnicate 'x'\n", False, "refused"),
    (2, "error: something went wrong\n", False, "unclean"),             # not located
    (2, "", False, "unclean"),                                          # no message at all
    (1, "Traceback (most recent call last):\n  File ...\nKeyError: 'status'\n", False, "traceback"),
    (2, "error: a: b: c\nTraceback (most recent call last):\n", False, "traceback"),
    (0, "", False, "ok"),
    (0, "x.py:12: RuntimeWarning: overflow encountered\n", False, "unclean"),
    (2, "x.py:162: UserWarning: loadtxt: no data\nerror: t.csv: not a CSV\n", False, "unclean"),
    (None, "", True, "hang"),
    (-9, "", False, "unclean"),
])
def test_the_classifier_on_outcomes_of_known_class(rc, err, hung, expected):
    assert attack.classify(_case(), attack.Outcome(rc, "", err, 1.0, hung)) == expected


def test_damaged_outputs_are_seen(tmp_path):
    (tmp_path / "ok.csv").write_text("a,b\n1,2\n")
    (tmp_path / "bad.json").write_text('{"a": ')
    (tmp_path / "half.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 100)
    (tmp_path / "half.html").write_text("<html><body>")
    (tmp_path / "bad.toml").write_text("a = [")
    (tmp_path / ".report.tmp-123-host").mkdir()
    (tmp_path / "x.csv.tmp").write_text("a\n")
    found = attack.damaged(tmp_path)
    names = sorted(f.split(":")[0] for f in found)
    assert names == [".report.tmp-123-host", "bad.json", "bad.toml", "half.html", "half.png", "x.csv.tmp"]


def test_snapshot_sees_every_change(tmp_path):
    (tmp_path / "a").write_text("1")
    before = attack.snapshot(tmp_path)
    (tmp_path / "a").write_text("2")
    (tmp_path / "b").mkdir()
    assert attack.changes(before, attack.snapshot(tmp_path)) == ["changed a", "new b"]
