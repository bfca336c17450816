"""Point items of a rubric scored by hand (free exercises, ``exercise.system = "free"``).

The systems are zero-order Sugeno systems whose output is known in closed form: input ``a`` in
[0, 10] with ``lo = trimf [0, 0, 10]`` and ``hi = trimf [0, 10, 10]`` (μ_lo = 1 − a/10, μ_hi = a/10,
summing to 1), rules ``a is lo → y = 0`` and ``a is hi → y = c``, weighted average: y(a, b) = c·a/10
for every b. The teacher solution has c = 10, so y = a. Item points are powers of two, so a
total names exactly the items that passed.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from workbench.errors import InputError
from workbench.exercise import load_exercise
from workbench.grading.rubric import score
from workbench.grading.submission import read_submission

ROOT = Path(__file__).resolve().parents[1]


def system(c: float = 10.0, lo: str = "[0.0, 0.0, 10.0]", hi: str = "[0.0, 10.0, 10.0]", name_a: str = "a") -> str:
    out = ('[outputs.y]\nuniverse = [0.0, 20.0]\nterms.zero = { shape = "constant", params = [0.0] }\n'
           f'terms.top = {{ shape = "constant", params = [{c!r}] }}\n')
    return ('name = "lin"\ntype = "sugeno"\n'
            f'[inputs.{name_a}]\nuniverse = [0.0, 10.0]\nterms.lo = {{ shape = "trimf", params = {lo} }}\n'
            f'terms.hi = {{ shape = "trimf", params = {hi} }}\n'
            '[inputs.b]\nuniverse = [0.0, 10.0]\nterms.any = { shape = "trapmf", params = [0.0, 0.0, 10.0, 10.0] }\n'
            + out +
            f'[[rules]]\nif = {{ {name_a} = "lo" }}\nthen = {{ y = "zero" }}\n'
            f'[[rules]]\nif = {{ {name_a} = "hi" }}\nthen = {{ y = "top" }}\n')


RUBRIC = """
[[rubric]]        # 1: validates
check = "validates"
points = 1

[[rubric]]        # 2: one point, y(5, 3) = 5 for the solution
check = "output_at"
at = { a = 5.0, b = 3.0 }
output = "y"
min = 4.9
max = 5.1
points = 2

[[rubric]]        # 4: two points, each must pass (all, not any)
check = "output_at"
at = [{ a = 2.0, b = 0.0 }, { a = 8.0, b = 0.0 }]
output = "y"
min = 1.5
max = 8.5
points = 4

[[rubric]]        # 8: non-decreasing in a
check = "monotone"
output = "y"
input = "a"
grid = 11
points = 8

[[rubric]]        # 16: non-increasing in a with steps up to 0.5 allowed (y = a steps by 1 on this grid)
check = "monotone"
output = "y"
input = "a"
direction = "decreasing"
grid = 11
slack = 0.5
points = 16

[[rubric]]        # 32: just above a difference of 0.1
check = "matches_solution"
grid = 11
tolerance = 0.1000001
points = 32

[[rubric]]        # 64: just below a difference of 0.1
check = "matches_solution"
grid = 11
tolerance = 0.0999999
points = 64

[[rubric]]        # 128: the points of pts.csv (a = 1, 5, 9)
check = "matches_solution"
points_file = "pts.csv"
tolerance = 0.5
points = 128
"""


def make_exercise(folder: Path, rubric: str = RUBRIC, constraints: str = "", points: str | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "starter.toml").write_text(system(c=5.0), encoding="utf-8")
    (folder / "solution.toml").write_text(system(c=10.0), encoding="utf-8")
    (folder / "pts.csv").write_text(points if points is not None else "a,b\n1,0\n5,5\n9,10\n", encoding="utf-8")
    (folder / "exercise.toml").write_text('[exercise]\nname = "lin"\ntitle = "By hand"\nsystem = "free"\n'
                                          'solution = "solution.toml"\n' + constraints + rubric, encoding="utf-8")
    return folder


@pytest.fixture(scope="module")
def exercise(tmp_path_factory):
    return load_exercise(make_exercise(tmp_path_factory.mktemp("lin")))


def graded(tmp_path, exercise, text, name="mine.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    sub = read_submission(name, path, exercise)
    return sub, score(exercise, sub, {}, {})


def test_the_solution_passes_all_but_the_decreasing_item(tmp_path, exercise):
    """y = a: 5 at a = 5; 2 and 8; steps of +1 (non-decreasing, and 1 > 0.5 against
    'decreasing'); differences 0 everywhere. 255 − 16 = 239."""
    sub, items = graded(tmp_path, exercise, system(c=10.0))
    assert sub.valid, sub.problems
    assert [i.earned for i in items] == [1, 2, 4, 8, 0, 32, 64, 128]
    assert items[4].lines[0].value == pytest.approx(1.0)


def test_a_difference_just_inside_and_just_outside_the_tolerance(tmp_path, exercise):
    """c = 10.1: y = 1.01·a, 5.05 at a = 5 (inside 4.9…5.1); 2.02 and 8.08; the largest
    difference to y = a is 0.1 at a = 10: inside 0.1000001, outside 0.0999999; at the points of
    pts.csv 0.01, 0.05, 0.09 ≤ 0.5. 1 + 2 + 4 + 8 + 32 + 128 = 175."""
    _, items = graded(tmp_path, exercise, system(c=10.1))
    assert [i.earned for i in items] == [1, 2, 4, 8, 0, 32, 0, 128]
    assert items[5].lines[0].value == pytest.approx(0.1) and items[6].lines[0].value == pytest.approx(0.1)
    assert "at a = 10" in items[6].lines[0].measured
    assert items[7].lines[0].value == pytest.approx(0.09)


def test_every_point_of_an_item_must_pass(tmp_path, exercise):
    """c = 10.7: y(2) = 2.14 passes 1.5…8.5 but y(8) = 8.56 does not, so the item earns 0 (all,
    not any); y(5) = 5.35 is outside 4.9…5.1; differences 0.7 (grid) and 0.63 (a = 9). 1 + 8 = 9."""
    _, items = graded(tmp_path, exercise, system(c=10.7))
    assert [i.earned for i in items] == [1, 0, 0, 8, 0, 0, 0, 0]
    assert [(ln.passed, round(ln.value, 6)) for ln in items[2].lines] == [(True, 2.14), (False, 8.56)]
    assert items[2].lines[1].measured == "y = 8.56 at a = 8, b = 0"
    assert items[7].lines[0].value == pytest.approx(0.63)


def test_no_rule_fired_at_a_point_fails_it(tmp_path, exercise):
    """lo = trimf [0, 0, 4], hi = trimf [6, 10, 10]: no rule fires for 4 ≤ a ≤ 6, so y(5, 3) is
    NaN ("no rule fired": fails); y(2) = 0 (only lo fires) is below 1.5; the monotone sweep meets
    NaN at a = 4; the grid has points where only the solution fires (a = 4, 5, 6), a mismatch
    whatever the tolerance; at pts.csv y(1) = 0 against 1. Only 'validates' passes: 1."""
    sub, items = graded(tmp_path, exercise, system(lo="[0.0, 0.0, 4.0]", hi="[6.0, 10.0, 10.0]"))
    assert sub.valid
    assert [i.earned for i in items] == [1, 0, 0, 0, 0, 0, 0, 0]
    assert math.isnan(items[1].lines[0].value) and items[1].lines[0].measured == "y = no rule fired at a = 5, b = 3"
    assert items[3].lines[0].measured == "no rule of y fires at a = 4, b = 0"
    assert "33 point(s) where only one system fires a rule (first: yours fires none at a = 4, b = 0)" in items[5].lines[0].measured


def test_an_invalid_submission_earns_nothing_and_is_not_evaluated(tmp_path, exercise):
    sub, items = graded(tmp_path, exercise, system().replace('params = [0.0, 10.0, 10.0]', 'params = [10.0, 0.0, 10.0]'))
    assert sub.status == "invalid" and [i.earned for i in items] == [0] * 8 and all(not i.lines for i in items)


# -- hostile submissions: a located reason in the row, the batch goes on --------------------------

def test_other_input_names_than_the_exercise_expects(tmp_path, exercise):
    sub, items = graded(tmp_path, exercise, system(name_a="x"))
    assert sub.status == "constraints" and sum(i.earned for i in items) == 0
    assert [str(p) for p in sub.problems] == [
        "mine.toml: inputs: needs an input named 'a' (this exercise evaluates at points of a, b)",
        "mine.toml: inputs.x: is not an input of this exercise: its points give values for a, b only; rename or remove it"]


def test_a_submission_may_not_raise_a_variable_resolution_past_the_cap(tmp_path, exercise):
    text = system().replace("[inputs.b]\nuniverse = [0.0, 10.0]", "[inputs.b]\nuniverse = [0.0, 10.0]\nresolution = 20001")
    sub, _ = graded(tmp_path, exercise, text)
    assert [str(p) for p in sub.problems] == ["mine.toml: inputs.b.resolution: 20001 is above this exercise's 401"]


@pytest.fixture(scope="module")
def tipping_class(tmp_path_factory):
    """The shipped tipping exercise on a class of hostile and ordinary submissions, graded once."""
    from workbench.fuzzy.fis import dumps_fis
    from workbench.fuzzy.io import load
    from workbench.grading.grade import grade_class

    folder = tmp_path_factory.mktemp("tipclass")
    tutorial = ROOT / "exercises" / "tipping" / "teacher" / "solution.toml"
    (folder / "tutorial.toml").write_text(tutorial.read_text(encoding="utf-8"), encoding="utf-8")
    (folder / "tutorial.fis").write_text(dumps_fis(load(tutorial)), encoding="utf-8")
    (folder / "sugeno.toml").write_text((ROOT / "rulebases" / "examples" / "tipper_sugeno.toml").read_text(encoding="utf-8"),
                                        encoding="utf-8")
    (folder / "renamed.toml").write_text(tutorial.read_text(encoding="utf-8").replace("quality", "food"), encoding="utf-8")
    (folder / "starter.toml").write_text((ROOT / "exercises" / "tipping" / "starter.toml").read_text(encoding="utf-8"),
                                         encoding="utf-8")
    out = tmp_path_factory.mktemp("tipout")
    return grade_class(ROOT / "exercises" / "tipping", [folder], out, teacher=True), out


def test_tipping_class_scores(tipping_class):
    """The tutorial scores 100 as .toml and as .fis; the starter 20 (validates 10, the three low
    tips 10: 5.52, 4.33, 5.35 ≤ 9; everything else fails, see exercises/tipping/exercise.toml)."""
    result, out = tipping_class
    scores = {g.submission.id: (g.submission.status, g.score) for g in result.graded}
    assert scores == {"tutorial.toml": ("valid", 100), "tutorial.fis": ("valid", 100), "starter.toml": ("valid", 20),
                      "sugeno.toml": ("constraints", 0), "renamed.toml": ("constraints", 0)}
    assert result.runs == 0


def test_tipping_rows_say_why(tipping_class):
    result, out = tipping_class
    rows = {r["submission"]: r for r in csv.DictReader((out / "summary.csv").open(encoding="utf-8"))}
    assert rows["sugeno.toml"]["status"] == "constraints"
    # the values of the point items, for the teacher's spreadsheet: the tutorial's 19.8476 %, its
    # 0.0017 % step down along service (inside the 0.01 % slack), its own difference 0
    assert (rows["tutorial.toml"]["item3_point 1"], rows["tutorial.toml"]["item5_worst_step"],
            rows["tutorial.toml"]["item7_tip"]) == ("19.8476", "0.00170735", "0")
    reasons = {g.submission.id: [str(p) for p in g.submission.problems] for g in result.graded}
    assert "sugeno.toml: type: is 'sugeno'; this exercise asks for a Mamdani system (fuzzy output terms, not " \
           "constant or linear ones)" in reasons["sugeno.toml"]
    assert "renamed.toml: inputs.food: is not an input of this exercise: its points give values for quality, " \
           "service only; rename or remove it" in reasons["renamed.toml"]
    md = (out / "submissions" / "sugeno.toml" / "feedback.md").read_text(encoding="utf-8")
    assert "type: is 'sugeno'" in md


def test_tipping_feedback_shows_the_points_and_the_surface(tipping_class):
    result, out = tipping_class
    page = out / "submissions" / "starter.toml"
    md = (page / "feedback.md").read_text(encoding="utf-8")
    assert "| failed | The tutorial's own point: tip at quality 6.5, service 9.8 between 19 and 20.5 % | 0 / 20 | " \
           "tip = 13 % at quality = 6.5, service = 9.8 | between 19 % and 20.5 % |" in md
    assert "point 2: tip = 4.333 % at quality = 2, service = 0 | ≤ 9 % |" in md
    assert "![tip over quality, service](surface_tip.png)" in md and (page / "surface_tip.png").stat().st_size > 1000
    assert "How your robot drove" not in md
    assert "teacher/points.csv" not in md   # the teacher's file is not named to students


# -- the exercise file: bad point items stop grading with a located error (exit 2) ----------------

@pytest.mark.parametrize("rubric, constraints, points, expected", [
    ('[[rubric]]\ncheck = "matches_solution"\ngrid = 1000\ntolerance = 1.0\npoints = 1\n', "", None,
     "rubric[0].grid: 1000^2 = 1000000 points; at most 40000"),
    ('[[rubric]]\ncheck = "monotone"\noutput = "y"\ninput = "a"\ngrid = 500\npoints = 1\n', "", None,
     "rubric[0].grid: 500^2 = 250000 points; at most 40000 (hold more inputs in 'at' or lower grid)"),
    ('[[rubric]]\ncheck = "matches_solution"\npoints_file = "pts.csv"\ntolerance = 1.0\npoints = 1\n', "",
     "a,b\n1,0\nnan,1\n2,inf\n", "pts.csv: line 3, column a: must be a finite number"),
    ('[[rubric]]\ncheck = "matches_solution"\npoints_file = "pts.csv"\ntolerance = 1.0\npoints = 1\n', "",
     "a,b\n1,0\n12,1\n", "pts.csv: line 3, column a: 12 is outside the universe [0, 10]"),
    ('[[rubric]]\ncheck = "output_at"\nat = { a = nan, b = 1.0 }\noutput = "y"\nmax = 1.0\npoints = 1\n', "", None,
     "rubric[0].at[0].a: must be a finite number"),
    ('[[rubric]]\ncheck = "output_at"\nat = { a = 1.0, c = 1.0 }\noutput = "z"\nmax = 1.0\npoints = 1\n', "", None,
     "rubric[0].output: unknown output of the starter 'z'"),
    ('[[rubric]]\ncheck = "metric"\nmetric = "total_error"\nmax = 1.0\npoints = 1\n', "", None,
     "rubric[0].check: 'metric' needs the robot (its runs or commands)"),
    ('[[rubric]]\ncheck = "validates"\npoints = 1\n', '[constraints]\nrequired_signals = ["e1"]\n', None,
     "constraints.required_signals: applies only to robot exercises"),
])
def test_bad_point_items_are_located(tmp_path, rubric, constraints, points, expected):
    folder = make_exercise(tmp_path / "ex", rubric, constraints, points)
    with pytest.raises(InputError) as info:
        load_exercise(folder)
    assert any(expected in str(p) for p in info.value.problems), [str(p) for p in info.value.problems]


def test_a_robot_exercise_needs_a_scenario(tmp_path):
    folder = make_exercise(tmp_path / "ex", '[[rubric]]\ncheck = "validates"\npoints = 1\n')
    text = (folder / "exercise.toml").read_text(encoding="utf-8").replace('system = "free"\n', "")
    (folder / "exercise.toml").write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match=r"scenarios: a robot exercise needs at least one \[\[scenarios\]\] entry"):
        load_exercise(folder)


def test_an_output_at_point_with_a_missing_or_unknown_input(tmp_path):
    folder = make_exercise(tmp_path / "ex", '[[rubric]]\ncheck = "output_at"\nat = { a = 1.0, c = 1.0 }\noutput = "y"\n'
                                            'max = 1.0\npoints = 1\n')
    with pytest.raises(InputError) as info:
        load_exercise(folder)
    messages = [str(p) for p in info.value.problems]
    assert any("rubric[0].at.c: unknown input of the starter 'c'" in m for m in messages), messages
    assert any(m.endswith("rubric[0].at: gives no value for input(s) b") for m in messages), messages


def test_the_shipped_exercises_are_their_old_files_migrated():
    """Every shipped starter and teacher solution is what `workbench migrate` makes of the file it
    was before (kept in tests/data/fuzzy/old_form)."""
    from workbench.fuzzy.io import migrate_text

    old = ROOT / "tests" / "data" / "fuzzy" / "old_form"
    for path in sorted(old.glob("*.toml")):
        name, kind = path.stem.rsplit("_", 1)
        shipped = ROOT / "exercises" / name / ("starter.toml" if kind == "starter" else "teacher/solution.toml")
        assert migrate_text(path.read_text(encoding="utf-8"), str(path))[0] == shipped.read_text(encoding="utf-8"), shipped


# -- robot exercises: constraints by binding ------------------------------------------------------

def test_robot_exercise_constrains_by_binding(tmp_path):
    """range_lag (tests/data/grade) requires the signals range_error and heading_error: a starter
    without its [binding] is a free-standing system there (its names do not bind by name: the
    output 'v' does, the inputs do too, so drop the binding AND rename an input); the tipping
    tutorial binds nothing; an old-form file still grades, with its one-line note as a warning."""
    ex = load_exercise(ROOT / "tests" / "data" / "grade")
    text = (ROOT / "exercises" / "range_lag" / "teacher" / "solution.toml").read_text(encoding="utf-8")
    unbound = text.split("\n[binding]")[0].split("# How the robot's tracking controller")[0]
    unbound = unbound.replace("[inputs.range_error]", "[inputs.distance]").replace('range_error = "', 'distance = "')
    for name, body in (("unbound.toml", unbound),
                       ("tipping.toml", (ROOT / "exercises" / "tipping" / "teacher" / "solution.toml").read_text(encoding="utf-8"))):
        (tmp_path / name).write_text(body, encoding="utf-8")
        sub = read_submission(name, tmp_path / name, ex)
        assert sub.status == "constraints", (name, sub.status, sub.problems)
        assert [p.location for p in sub.problems][:1] == ["binding"], sub.problems
        assert "is not bound to the robot: add a [binding] table" in sub.problems[0].message
    old = ROOT / "tests" / "data" / "fuzzy" / "old_form" / "range_lag_solution.toml"
    sub = read_submission("old.toml", old, ex)
    assert sub.valid and any("workbench migrate" in w.message for w in sub.warnings)


def test_a_binding_that_reads_the_wrong_signal_is_located(tmp_path):
    ex = load_exercise(ROOT / "tests" / "data" / "grade")
    text = (ROOT / "exercises" / "range_lag" / "teacher" / "solution.toml").read_text(encoding="utf-8")
    path = tmp_path / "e1.toml"
    path.write_text(text.replace('heading_error = "heading_error"', 'heading_error = "e3"'), encoding="utf-8")
    sub = read_submission("e1.toml", path, ex)
    assert sub.status == "constraints"
    assert [str(p) for p in sub.problems] == ["e1.toml: binding.inputs: needs an input reading the signal 'heading_error'"]
