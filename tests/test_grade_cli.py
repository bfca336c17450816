"""``workbench grade`` as a user runs it: parallel grading with exit 0, and exit 2 with one located
line (no traceback) for a bad exercise or bad arguments."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]
EXERCISE = "tests/data/grade"
SOLUTION = "exercises/range_lag/teacher/solution.toml"
STARTER = "exercises/range_lag/starter.toml"


def test_grade_class_on_two_workers(tmp_path):
    (tmp_path / "class").mkdir()
    (tmp_path / "class" / "empty.toml").write_text("")
    r = run_cli("grade", EXERCISE, SOLUTION, STARTER, str(tmp_path / "class"), "--out", str(tmp_path / "out"), "--workers", "2")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].split() == ["100", "/", "100", "solution.toml"]
    assert any(line.split()[:4] == ["0", "/", "100", "empty.toml"] and "(empty:" in line for line in lines)
    assert "graded 3 submission(s), 4 run(s)" in r.stdout
    assert (tmp_path / "out" / "leaderboard.html").is_file() and (tmp_path / "out" / "summary.csv").is_file()


def _one_error_line(r, *words):
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    errors = [line for line in r.stderr.splitlines() if line.startswith("error: ")]
    assert errors and all(w in errors[0] for w in words), r.stderr
    return errors


def test_missing_exercise_exit_2(tmp_path):
    _one_error_line(run_cli("grade", str(tmp_path / "nope"), SOLUTION), "nope: not found: name an exercise.toml or the folder")


def test_bad_exercise_key_exit_2_located(tmp_path):
    text = (ROOT / EXERCISE / "exercise.toml").read_text().replace("[constraints]", "[constraints]\nmax_rulez = 3")
    (tmp_path / "exercise.toml").write_text(text.replace("../../../", (ROOT.as_posix() + "/")).replace(
        'file = "teacher/', f'file = "{(ROOT / EXERCISE).as_posix()}/teacher/'))
    errors = _one_error_line(run_cli("grade", str(tmp_path), SOLUTION),
                             "exercise.toml: constraints.max_rulez: unknown key 'max_rulez' (did you mean 'max_rules'?)")
    assert len(errors) == 1


def test_missing_submission_and_bad_workers_exit_2(tmp_path):
    _one_error_line(run_cli("grade", EXERCISE, str(tmp_path / "gone.toml")), "argument SUBMISSION", "not found")
    _one_error_line(run_cli("grade", EXERCISE, SOLUTION, "--workers", "0", "--out", str(tmp_path)),
                    "argument --workers: must be >= 1")


def test_folder_without_rule_files_exit_2(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    _one_error_line(run_cli("grade", EXERCISE, str(tmp_path)), "no .toml or .fis files found")


def test_check_accepts_every_shipped_exercise():
    r = run_cli("check", *[str(p.relative_to(ROOT)) for p in sorted((ROOT / "exercises").glob("*/exercise.toml"))])
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("(exercise)") == 5   # four robot exercises and the free tipping exercise
