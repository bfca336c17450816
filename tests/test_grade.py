"""Grading a class: every kind of submission is graded and reported, broken ones score 0 with their
reason and never stop the batch, and hidden scenarios are never revealed to students."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import pytest

from workbench.grading.grade import grade_class
from workbench.grading.submission import collect, read_submission, slug
from workbench.exercise import load_exercise

ROOT = Path(__file__).resolve().parents[1]
EXERCISE = ROOT / "tests" / "data" / "grade"
STARTER = ROOT / "exercises" / "range_lag" / "starter.toml"
SOLUTION = ROOT / "exercises" / "range_lag" / "teacher" / "solution.toml"
HIDDEN_SECRETS = ("secret_noise", "hidden_secret", "secret_scenario_title", "a secret description", "424242",
                  "1.0731", "0.8123", "0.2468", "0.0013579", "teacher/")


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """A folder with a valid, an invalid, an empty and a binary file, graded once."""
    folder = tmp_path_factory.mktemp("class")
    (folder / "valid.toml").write_text(SOLUTION.read_text(), encoding="utf-8")
    (folder / "invalid.toml").write_text(STARTER.read_text().replace('signal = "range_error"', 'signal = "range_eror"')
                                         .replace('params = [0.0, 0.03, 0.06]', 'params = [0.06, 0.03, 0.0]'),
                                         encoding="utf-8")
    (folder / "empty.toml").write_bytes(b"")
    (folder / "binary.fis").write_bytes(bytes(range(256)) * 4)
    (folder / "notes.txt").write_text("not a submission")
    out = tmp_path_factory.mktemp("out")
    return grade_class(EXERCISE, [folder], out, workers=1), out


def _by_id(result):
    return {g.submission.id: g for g in result.graded}


def test_folder_grades_all_four_and_reports_each(graded):
    result, out = graded
    g = _by_id(result)
    assert sorted(g) == ["binary.fis", "empty.toml", "invalid.toml", "valid.toml"]   # notes.txt is not a submission
    assert g["valid.toml"].score == g["valid.toml"].max_score == 100
    assert [(k, g[k].submission.status, g[k].score) for k in ("invalid.toml", "empty.toml", "binary.fis")] == \
        [("invalid.toml", "invalid", 0), ("empty.toml", "empty", 0), ("binary.fis", "binary", 0)]
    rows = {r["submission"]: r for r in csv.DictReader((out / "summary.csv").open(encoding="utf-8"))}
    assert rows["valid.toml"]["rank"] == "1" and rows["valid.toml"]["score"] == "100"
    assert rows["empty.toml"]["status"] == "empty" and "empty" in rows["empty.toml"]["reason"]
    assert rows["binary.fis"]["status"] == "binary"
    board = (out / "leaderboard.html").read_text(encoding="utf-8")
    assert all(name in board for name in g)


def test_invalid_feedback_lists_every_located_problem(graded):
    result, out = graded
    md = (out / "submissions" / "invalid.toml" / "feedback.md").read_text(encoding="utf-8")
    assert "Not graded: what to fix first" in md
    assert "invalid.toml: inputs.range_error.signal: must be one of" in md and "got 'range_eror'" in md
    assert "invalid.toml: inputs.range_error.terms.VN: trimf parameters [a, b, c] must be in non-decreasing order" in md
    assert "workbench check invalid.toml" in md


def test_empty_and_binary_feedback_say_what_to_do(graded):
    _, out = graded
    empty = json.loads((out / "submissions" / "empty.toml" / "feedback.json").read_text(encoding="utf-8"))
    binary = json.loads((out / "submissions" / "binary.fis" / "feedback.json").read_text(encoding="utf-8"))
    assert empty["score"] == 0 and "start from the starter" in empty["reason"]
    assert binary["score"] == 0 and "plain text" in binary["reason"]


def test_valid_feedback_shows_measured_values_thresholds_and_path(graded):
    _, out = graded
    folder = out / "submissions" / "valid.toml"
    md = (folder / "feedback.md").read_text(encoding="utf-8")
    assert "| passed | Mean position error from t = 3 s on | 50 / 50 | visible_eight: " in md
    assert "≤ 0.03 m" in md
    assert "![path on visible_eight](path_visible_eight.png)" in md
    assert sorted(p.name for p in folder.iterdir()) == ["feedback.html", "feedback.json", "feedback.md",
                                                        "path_visible_eight.png"]
    assert "data:image/png;base64," in (folder / "feedback.html").read_text(encoding="utf-8")


def test_hidden_scenarios_never_revealed(graded):
    result, out = graded
    student_files = [p for p in out.rglob("*") if p.is_file() and p.suffix in (".md", ".html", ".json", ".csv")]
    assert student_files
    for path in student_files:
        text = path.read_text(encoding="utf-8")
        for secret in HIDDEN_SECRETS:
            assert secret not in text, f"{path.relative_to(out)} reveals {secret!r}"
    md = (out / "submissions" / "valid.toml" / "feedback.md").read_text(encoding="utf-8")
    assert "hidden scenario 1: passed" in md


def test_starter_scores_low_but_runs_and_hidden_fails_without_values(tmp_path):
    result = grade_class(EXERCISE, [STARTER], tmp_path, workers=1, figures=False)
    (g,) = result.graded
    # By item: it validates (10) and has no coverage hole (10); its wide range terms make it trail
    # the reference by 5–6 cm, above the 3 cm mean-error limit on both scenarios (0 of 50), while it
    # stays well inside the hidden 10 cm corridor (30): 50 of 100.
    assert g.submission.valid and [i.earned for i in g.items] == [10, 10, 0, 30] and g.score == 50
    md = (tmp_path / "submissions" / "starter.toml" / "feedback.md").read_text(encoding="utf-8")
    assert "| failed | Mean position error from t = 3 s on | 0 / 50 | visible_eight: 0.05" in md
    assert "hidden scenario 1: failed |  |" in md


def _sub(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data) if isinstance(data, bytes) else path.write_text(data, encoding="utf-8")
    return path


@pytest.mark.parametrize("name, data, status, words", [
    ("huge.toml", "# " + "x" * 9000 + "\n", "too_large", "at most 8 KiB"),
    ("nested.toml", "a = " + "[" * 3000 + "]" * 3000 + "\n", "invalid", "nested too deeply"),
    ("latin1.toml", "name = \"caf\xe9\"\n".encode("latin-1"), "binary", "UTF-8"),
    ("python.toml", "__import__('os').system('touch /tmp/pwned')\n", "invalid", "TOML syntax error"),
    ("scenario.toml", (ROOT / "scenarios" / "figure8.toml").read_text(), "invalid", "unknown key 'trajectory'"),
    ("inf.toml", STARTER.read_text().replace("params = [0.0, 0.0, 0.03]", "params = [0.0, 0.0, inf]"), "invalid",
     "finite"),
    ("sugeno.fis", "[System]\nName='x'\nType='sugeno'\n", "invalid", "NumInputs: missing (file truncated?)"),
    ("rules.toml", STARTER.read_text() + "".join(f'\n[[rules]]\nif = {{ range_error = "Z" }}\nthen = {{ v = "VVS" }}\nweight = {0.5 + i / 100}\n'
                                                 for i in range(30)), "constraints", "at most 30"),
    ("notes.txt", "hello", "not_rulebase", ".toml or .fis"),
], ids=lambda v: v if isinstance(v, str) and len(v) < 20 and "\n" not in v else "")
def test_broken_or_hostile_submission_scores_zero_with_reason(tmp_path, name, data, status, words):
    ex = load_exercise(EXERCISE)
    sub = read_submission(name, _sub(tmp_path, name, data), ex)
    assert sub.status == status, (sub.reason, sub.problems)
    assert words in sub.reason + " ".join(str(p) for p in sub.problems)
    assert sub.rulebase is None and sub.text == ""
    assert not Path("/tmp/pwned").exists()


def test_constraints_break_gives_zero_with_located_reasons(tmp_path):
    text = STARTER.read_text().replace('shape = "trimf", params = [0.0, 0.0, 0.03]', 'shape = "gaussmf", params = [0.0, 0.01]')
    ex = load_exercise(ROOT / "exercises" / "range_lag")
    sub = read_submission("mine.toml", _sub(tmp_path, "mine.toml", text), ex)
    assert sub.status == "constraints"
    assert [str(p) for p in sub.problems] == [
        "mine.toml: inputs.range_error.terms.Z.shape: 'gaussmf' is not allowed here; use one of trimf, trapmf"]
    locked = read_submission("l.toml", _sub(tmp_path, "l.toml", STARTER.read_text().replace("[-13.0, -13.0, -8.0]", "[-13.0, -12.0, -8.0]")), ex)
    assert [str(p) for p in locked.problems] == [
        "l.toml: outputs.omega: is locked in this exercise and must stay as in the starter; changed: "
        "term VSN: trimf [-13, -13, -8] → trimf [-13, -12, -8]"]


@pytest.mark.skipif(not hasattr(os, "symlink"), reason="no symbolic links")
def test_links_are_not_followed_outside_the_submission(tmp_path):
    outside = tmp_path / "outside.toml"
    outside.write_text(SOLUTION.read_text())
    folder = tmp_path / "class"
    folder.mkdir()
    (folder / "alice.toml").symlink_to(outside)
    (folder / "sub").symlink_to(tmp_path, target_is_directory=True)
    found, problems = collect([folder])
    assert [sid for sid, _ in found] == ["alice.toml"] and not problems
    sub = read_submission("alice.toml", folder / "alice.toml", load_exercise(EXERCISE))
    assert sub.status == "link"


def test_fis_submission_graded_like_toml(tmp_path):
    from workbench.fuzzy.definition import load
    from workbench.fuzzy.fis import dumps_fis

    (tmp_path / "sol.fis").write_text(dumps_fis(load(SOLUTION)), encoding="utf-8")
    result = grade_class(EXERCISE, [tmp_path / "sol.fis"], tmp_path / "out", workers=1, figures=False)
    assert result.graded[0].submission.valid and result.graded[0].score == 100


def test_same_file_name_twice_gets_two_ids_and_folders():
    found, _ = collect([STARTER, STARTER])
    assert [sid for sid, _ in found] == ["starter.toml", "starter.toml (2)"]
    assert slug("starter.toml (2)").startswith("starter.toml_2+")   # the one slug of workbench.files: marked, never equal to another


def test_failing_run_scores_its_items_zero_and_the_batch_goes_on(tmp_path):
    hole = STARTER.read_text().replace("[0.3, 0.6, 1.0, 1.0]", "[0.3, 0.6, 0.7, 0.7]").replace(
        'no_rule_fired = "hold"', 'no_rule_fired = "error"')
    far = STARTER.read_text()
    (tmp_path / "hole.toml").write_text(hole)
    (tmp_path / "ok.toml").write_text(far)
    ex_dir = tmp_path / "ex"
    ex_dir.mkdir()
    text = (EXERCISE / "exercise.toml").read_text().replace("../../../", ROOT.as_posix() + "/").replace(
        'file = "teacher/', f'file = "{EXERCISE.as_posix()}/teacher/')
    # start 0.8 m away from the reference: the range error leaves the covered part at once
    scenario = (ROOT / "scenarios" / "paper.toml").read_text()
    (ex_dir / "far.toml").write_text(scenario)
    (ex_dir / "exercise.toml").write_text(text.replace(f'{ROOT.as_posix()}/scenarios/figure8.toml', "far.toml"))
    result = grade_class(ex_dir, [tmp_path / "hole.toml", tmp_path / "ok.toml"], tmp_path / "out", workers=1, figures=False)
    g = _by_id(result)
    assert g["ok.toml"].score > 0
    failed = g["hole.toml"].items[2]
    assert failed.earned == 0
    assert failed.lines[0].measured.startswith("the run failed: SimulationError: no fuzzy rule fired for output 'v' at t = 0 s")
    assert failed.lines[1].measured == "" and failed.lines[1].scenario == "hidden scenario 1"


def test_ids_with_the_same_folder_name_get_distinct_folders(tmp_path):
    (tmp_path / "a b.toml").write_text("")
    (tmp_path / "a_b.toml").write_text("")
    result = grade_class(EXERCISE, [tmp_path], tmp_path / "out", workers=1)
    folders = sorted(p.name for p in (tmp_path / "out" / "submissions").iterdir())
    assert len(folders) == 2 and folders[0] == "a_b.toml" and folders[1].startswith("a_b.toml+")   # files.slug marks "a b"
    assert len(result.graded) == 2
