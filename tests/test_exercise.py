"""Exercises: every shipped exercise loads, its reference solution scores full marks and its starter
runs but scores low; a bad exercise file fails with every problem located."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.errors import InputError
from workbench.exercise import check_file, load_exercise
from workbench.grading.grade import grade_class

ROOT = Path(__file__).resolve().parents[1]
EXERCISES = sorted(p.parent.name for p in (ROOT / "exercises").glob("*/exercise.toml"))


def test_at_least_four_exercises_of_rising_level():
    levels = [load_exercise(ROOT / "exercises" / n).definition.exercise.level for n in EXERCISES]
    assert len(EXERCISES) >= 4
    assert sorted(set(levels)) == [1, 2, 3, 4]


@pytest.mark.parametrize("name", EXERCISES)
def test_shipped_exercise_checks_clean(name):
    assert check_file(ROOT / "exercises" / name / "exercise.toml") == []


@pytest.mark.parametrize("name", EXERCISES)
def test_solution_full_marks_starter_low_but_runs(name, tmp_path):
    folder = ROOT / "exercises" / name
    ex = load_exercise(folder)
    info = ex.definition.exercise
    result = grade_class(folder, [folder / info.starter, folder / str(info.solution)], tmp_path, workers=1, figures=False)
    by_id = {g.submission.id: g for g in result.graded}
    solution, starter = by_id["solution.toml"], by_id["starter.toml"]
    assert solution.score == solution.max_score, [(i.text, i.lines) for i in solution.items if i.earned == 0]
    assert starter.submission.valid
    assert all(run["ok"] for run in starter.runs.values())
    assert starter.score <= 0.5 * starter.max_score      # the exercise rule of docs/teaching.md: a starter scores low


def _exercise(tmp_path: Path, rubric: str, scenarios: str | None = None) -> Path:
    (tmp_path / "starter.toml").write_text((ROOT / "exercises/range_lag/starter.toml").read_text())
    scenarios = scenarios or f'[[scenarios]]\nname = "a"\nfile = "{(ROOT / "scenarios/figure8.toml").as_posix()}"\n'
    path = tmp_path / "exercise.toml"
    path.write_text(f'[exercise]\nname = "t"\ntitle = "T"\n\n{scenarios}\n{rubric}', encoding="utf-8")
    return path


def test_bad_rubric_items_all_located(tmp_path):
    path = _exercise(tmp_path, '[[rubric]]\ncheck = "metric"\nmetric = "totl_error"\nmax = 1.0\npoints = 5\n'
                               '[[rubric]]\ncheck = "corridor"\nhalf_width = 0.1\nscenarios = ["b"]\npoints = 5\n'
                               '[[rubric]]\ncheck = "metric"\nmetric = "total_error"\npoints = 5\n'
                               '[[rubric]]\ncheck = "beats"\ncontroller = "mcp"\npoints = 5\n'
                               '[[rubric]]\ncheck = "speed"\npoints = 5\n')
    with pytest.raises(InputError) as err:
        load_exercise(path)
    text = str(err.value)
    assert "rubric[4].check: unknown check 'speed'" in text
    # the other items are checked once the file validates
    path = _exercise(tmp_path, '[[rubric]]\ncheck = "metric"\nmetric = "totl_error"\nmax = 1.0\npoints = 5\n'
                               '[[rubric]]\ncheck = "corridor"\nhalf_width = 0.1\nscenarios = ["b"]\npoints = 5\n'
                               '[[rubric]]\ncheck = "metric"\nmetric = "total_error"\npoints = 5\n'
                               '[[rubric]]\ncheck = "beats"\ncontroller = "mcp"\npoints = 5\n')
    with pytest.raises(InputError) as err:
        load_exercise(path)
    lines = str(err.value).splitlines()
    assert any("rubric[0].metric: unknown metric 'totl_error' (did you mean 'total_error'?)" in x for x in lines)
    assert any("rubric[1].scenarios[0]: unknown scenario 'b'" in x for x in lines)
    assert any("rubric[2]: needs max or min" in x for x in lines)
    assert any("rubric[3].controller: unknown controller 'mcp'" in x for x in lines)


def test_missing_scenario_file_and_bad_starter_located(tmp_path):
    path = _exercise(tmp_path, '[[rubric]]\ncheck = "validates"\npoints = 1\n',
                     '[[scenarios]]\nname = "a"\nfile = "nowhere.toml"\n')
    (tmp_path / "starter.toml").write_text("name = 1\n")
    with pytest.raises(InputError) as err:
        load_exercise(path)
    text = str(err.value)
    assert f"{path}: scenarios[0].file: scenario file not found" in text
    assert f"{path}: exercise.starter: the starter does not load" in text


def test_seed_needs_a_disturbance_table(tmp_path):
    path = _exercise(tmp_path, '[[rubric]]\ncheck = "validates"\npoints = 1\n',
                     f'[[scenarios]]\nname = "a"\nfile = "{(ROOT / "scenarios/figure8.toml").as_posix()}"\nhidden = true\nseed = 3\n')
    with pytest.raises(InputError, match=r"scenarios\[0\]\.seed: .* has no \[disturbance\] table"):
        load_exercise(path)


def test_hidden_scenario_outside_teacher_folder_warns(tmp_path):
    path = _exercise(tmp_path, '[[rubric]]\ncheck = "validates"\npoints = 1\n',
                     f'[[scenarios]]\nname = "a"\nfile = "{(ROOT / "scenarios/figure8.toml").as_posix()}"\nhidden = true\n')
    warnings = [w.location for w in check_file(path)]
    assert "scenarios[0].file" in warnings and "exercise.readme" in warnings


def _shipped_rulebases() -> list[Path]:
    from workbench.check import kind_of

    return [p for p in sorted((ROOT / "exercises").glob("*/**/*.toml")) if kind_of(p) == "rulebase"]


RULEBASES = _shipped_rulebases()


def test_every_exercise_ships_its_starter_and_solution_as_rule_bases():
    """The round trip below runs on each exercise's starter and reference solution (and only on rule bases)."""
    names = {str(p.relative_to(ROOT / "exercises")) for p in RULEBASES}
    for name in EXERCISES:
        info = load_exercise(ROOT / "exercises" / name).definition.exercise
        assert f"{name}/{info.starter}" in names and f"{name}/{info.solution}" in names


@pytest.mark.parametrize("path", RULEBASES, ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_exercise_rulebases_round_trip(path):
    from workbench.fuzzy.definition import dumps, load, loads

    rb = load(path)
    assert loads(dumps(rb), "again") == rb


def test_every_rubric_check_has_a_scorer():
    import typing

    from workbench.exercise import RubricItem
    from workbench.grading.rubric import CHECKS

    kinds = {typing.get_args(m.model_fields["check"].annotation)[0] for m in typing.get_args(typing.get_args(RubricItem)[0])}
    assert kinds == set(CHECKS)
