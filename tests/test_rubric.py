"""The grading rubric scored by hand: a small exercise, real submissions read as a student hands
them in, and made-up runs whose measures are known exactly, so each item's verdict and the total
can be worked out on paper.

Item points are powers of two, so a total names exactly the items that passed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from workbench.exercise import load_exercise
from workbench.grading.rubric import score
from workbench.grading.submission import read_submission

ROOT = Path(__file__).resolve().parents[1]
SOLUTION = (ROOT / "exercises" / "range_lag" / "teacher" / "solution.toml").read_text(encoding="utf-8")
FIGURE8 = (ROOT / "scenarios" / "figure8.toml").as_posix()

def _item(i: int, check: str, points: int, note: str = "", **keys: object) -> str:
    lines = [f"[[rubric]]            # {i}{': ' + note if note else ''}", f'check = "{check}"']
    lines += [f"{k} = {v!r}".replace("'", '"') for k, v in keys.items()] + [f"points = {points}"]
    return "\n".join(lines) + "\n"


RUBRIC = "".join([
    _item(0, "validates", 1),
    _item(1, "no_coverage_holes", 2),
    _item(2, "coupled", 4, command="v"),
    _item(3, "metric", 8, "on every scenario", metric="mean_error", max=0.05),
    _item(4, "metric", 16, "on a only", metric="mean_error", max=0.05, scenarios=["a"]),
    _item(5, "beats", 32, "at most 2.01 × kanayama's", controller="kanayama", metric="mean_error", factor=2.01, scenarios=["a"]),
    _item(6, "beats", 64, "at most 1.99 × kanayama's", controller="kanayama", metric="mean_error", factor=1.99, scenarios=["a"]),
    _item(7, "beats", 128, "no samson baseline run is ever given", controller="samson", metric="mean_error",
          factor=100.0, scenarios=["a"]),
    _item(8, "corridor", 256, half_width=0.1, scenarios=["b"]),
    _item(9, "metric", 512, "a lower bound", metric="mean_error", min=0.05, scenarios=["b"]),
])

COUPLED_RULE = '\n[[rules]]\nif = { range_error = "Z", heading_error = "Z" }\nthen = { v = "VVS" }\n'
HOLE = ('terms.VBF = { shape = "trapmf", params = [0.05, 0.1, 1.0, 1.0] }',
        'terms.VBF = { shape = "trapmf", params = [0.9, 0.95, 1.0, 1.0] }')   # nothing fires for v in (0.1, 0.9)


@pytest.fixture(scope="module")
def exercise(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exercise")
    (folder / "starter.toml").write_text(SOLUTION, encoding="utf-8")
    (folder / "exercise.toml").write_text(
        '[exercise]\nname = "hand"\ntitle = "Scored by hand"\nsolution = "starter.toml"\n'
        f'[[scenarios]]\nname = "a"\nfile = "{FIGURE8}"\n[[scenarios]]\nname = "b"\nfile = "{FIGURE8}"\n' + RUBRIC,
        encoding="utf-8")
    return load_exercise(folder)


def submission(tmp_path, exercise, text, name="mine.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return read_submission(name, path, exercise)


def run(error: float, offset: float = 0.0, ok: bool = True, n: int = 50):
    """A run along the x axis at 0.2 m/s with a constant range error [m] (so mean_error = error)
    and the robot ``offset`` m beside the reference path (so path_deviation = |offset|)."""
    t = np.arange(n) * 0.1
    x_ref = 0.2 * t
    cols = {"t": t, "x": x_ref.copy(), "y": np.full(n, offset), "x_ref": x_ref, "y_ref": np.zeros(n),
            "range_error": np.full(n, error), "omega_cmd": np.zeros(n)}
    return {"ok": ok, "error": "" if ok else "SimulationError: boom", "columns": cols, "ts": 0.1, "band": 0.05}


def earned(items):
    return [item.earned for item in items]


RUNS = {"a": run(0.04), "b": run(0.06, offset=0.05)}
BASELINE = {("kanayama", "a"): run(0.02)}

# By hand, for a valid submission on RUNS and BASELINE (a: mean 0.04; b: mean 0.06, 0.05 m off the path):
# 3 fails (b: 0.06 > 0.05, all scenarios must pass); 4 passes (a: 0.04 ≤ 0.05);
# 5 passes (0.04 ≤ 2.01 × 0.02 = 0.0402); 6 fails (0.04 > 1.99 × 0.02 = 0.0398);
# 7 fails (no samson run to compare with); 8 passes (0.05 m ≤ 0.1 m); 9 passes (0.06 ≥ 0.05).
BY_HAND = [1, None, None, 0, 16, 32, 0, 0, 256, 512]


def test_a_coupled_submission_without_holes(tmp_path, exercise):
    sub = submission(tmp_path, exercise, SOLUTION + COUPLED_RULE)
    assert sub.valid, sub.problems
    items = score(exercise, sub, RUNS, BASELINE)
    assert earned(items) == [1, 2, 4, 0, 16, 32, 0, 0, 256, 512]
    assert sum(earned(items)) == 823


def test_a_submission_without_a_coupled_rule_loses_that_item_only(tmp_path, exercise):
    sub = submission(tmp_path, exercise, SOLUTION)
    items = score(exercise, sub, RUNS, BASELINE)
    assert earned(items) == [1, 2, 0, 0, 16, 32, 0, 0, 256, 512]
    assert items[2].lines[0].measured == "0 coupled rule(s)" and not items[2].lines[0].passed


def test_a_coverage_hole_fails_its_item_and_is_listed(tmp_path, exercise):
    assert HOLE[0] in SOLUTION
    sub = submission(tmp_path, exercise, SOLUTION.replace(*HOLE))
    assert sub.valid and any(w.message.startswith("coverage hole") for w in sub.warnings)
    items = score(exercise, sub, RUNS, BASELINE)
    assert earned(items) == [1, 0, 0, 0, 16, 32, 0, 0, 256, 512]
    assert items[1].lines and all("coverage hole" in line.measured for line in items[1].lines)


def test_an_item_on_all_scenarios_needs_every_one_of_them(tmp_path, exercise):
    """Item 3 passes on a and fails on b: 0 points. With b's mean error at 0.045 it passes on both."""
    sub = submission(tmp_path, exercise, SOLUTION)
    item = score(exercise, sub, RUNS, BASELINE)[3]
    assert [(line.scenario, line.passed) for line in item.lines] == [("a", True), ("b", False)]
    assert item.earned == 0
    both = score(exercise, sub, {"a": run(0.04), "b": run(0.045)}, BASELINE)[3]
    assert [line.passed for line in both.lines] == [True, True] and both.earned == 8


def test_beats_just_over_and_just_under_its_threshold(tmp_path, exercise):
    sub = submission(tmp_path, exercise, SOLUTION)
    items = score(exercise, sub, RUNS, BASELINE)
    over, under = items[5].lines[0], items[6].lines[0]
    assert over.passed and over.value == pytest.approx(0.04) and over.required == "≤ 0.0402 m (kanayama × 2.01)"
    assert not under.passed and under.required == "≤ 0.0398 m (kanayama × 1.99)"
    # the baseline itself: 0.04 against kanayama's 0.0201 (× 2.01 = 0.040401 ≥ 0.04) passes both
    close = score(exercise, sub, RUNS, {("kanayama", "a"): run(0.0201)})
    assert (close[5].earned, close[6].earned) == (32, 0)      # 1.99 × 0.0201 = 0.039999 < 0.04
    assert score(exercise, sub, RUNS, {("kanayama", "a"): run(0.0202)})[6].earned == 64   # 0.040198


def test_beats_without_a_baseline_fails(tmp_path, exercise):
    """No baseline run, or a failed one: nothing to compare with, the item fails, never passes."""
    sub = submission(tmp_path, exercise, SOLUTION)
    for baseline in ({}, {("kanayama", "a"): run(0.02, ok=False)}):
        items = score(exercise, sub, RUNS, baseline)
        assert items[5].earned == 0 and items[6].earned == 0
        assert items[5].lines[0].required.startswith("≤ not measurable")
    assert score(exercise, sub, RUNS, BASELINE)[7].earned == 0


def test_a_failed_run_fails_every_item_on_that_scenario(tmp_path, exercise):
    sub = submission(tmp_path, exercise, SOLUTION)
    items = score(exercise, sub, {"a": run(0.04), "b": run(0.0, ok=False)}, BASELINE)
    assert earned(items) == [1, 2, 0, 0, 16, 32, 0, 0, 0, 0]
    assert items[8].lines[0].measured == "the run failed: SimulationError: boom"
    assert score(exercise, sub, {"a": run(0.04)}, BASELINE)[8].earned == 0   # b never ran


def test_an_invalid_submission_earns_nothing(tmp_path, exercise):
    sub = submission(tmp_path, exercise, SOLUTION.replace('signal = "range_error"', 'signal = "range_eror"'))
    assert not sub.valid
    items = score(exercise, sub, RUNS, BASELINE)
    assert earned(items) == [0] * 10 and [i.points for i in items] == [1, 2, 4, 8, 16, 32, 64, 128, 256, 512]


def test_corridor_and_lower_bounds_at_their_edges(tmp_path, exercise):
    """A path 0.1 m off is inside a 0.1 m corridor (≤), 0.1001 m is not; a mean error of 0.0501 m
    meets min = 0.05, 0.0499 m does not."""
    sub = submission(tmp_path, exercise, SOLUTION)
    assert score(exercise, sub, {"a": run(0.04), "b": run(0.06, offset=-0.1)}, BASELINE)[8].earned == 256
    assert score(exercise, sub, {"a": run(0.04), "b": run(0.06, offset=0.1001)}, BASELINE)[8].earned == 0
    assert score(exercise, sub, {"a": run(0.04), "b": run(0.0501)}, BASELINE)[9].earned == 512
    assert score(exercise, sub, {"a": run(0.04), "b": run(0.0499)}, BASELINE)[9].earned == 0


def test_the_lines_a_student_reads(tmp_path, exercise):
    """Every item's text and each line's measured value and requirement, word for word."""
    coupled = submission(tmp_path, exercise, SOLUTION + COUPLED_RULE)
    items = score(exercise, coupled, RUNS, BASELINE)
    assert [i.text for i in items[:4]] == [
        "The file validates and meets the exercise's constraints",
        "No coverage holes: every input value inside the universes fires a rule of every output",
        "A rule for v reads two inputs at once (a coupled rule)", "Mean position error"]
    assert items[5].text == "Mean position error at most 2.01 × that of the kanayama controller"
    assert items[8].text == "The robot stays within 0.1 m of the reference path"
    line = items[2].lines[0]
    assert (line.scenario, line.passed, line.required) == ("", True, "at least 1")
    assert line.measured == f"1 coupled rule(s): {coupled.rulebase.label(len(coupled.rulebase.rules) - 1)}"
    assert [(ln.scenario, ln.measured, ln.required) for ln in items[3].lines] == [
        ("a", "0.04 m", "≤ 0.05 m"), ("b", "0.06 m", "≤ 0.05 m")]
    assert (items[8].lines[0].measured, items[8].lines[0].required) == ("0.05 m", "≤ 0.1 m")
    assert items[9].lines[0].required == "≥ 0.05 m"
    holes = score(exercise, submission(tmp_path, exercise, SOLUTION.replace(*HOLE), "h.toml"), RUNS, BASELINE)[1]
    assert all((ln.scenario, ln.passed, ln.required) == ("", False, "no hole") for ln in holes.lines)


def test_measures_use_the_runs_sample_time(tmp_path, exercise):
    """A metric in m·s (iae = Σ e·Ts) is measured with the run's own Ts: 50 × 0.04 m × 0.1 s = 0.2 m·s."""
    from workbench.grading.rubric import score_item
    from workbench.exercise import MetricItem

    sub = submission(tmp_path, exercise, SOLUTION)
    item = MetricItem(check="metric", metric="iae", max=0.25, points=1, scenarios=["a"], after=0.0)
    (line,) = score_item(item, exercise, sub, RUNS, BASELINE).lines
    assert line.value == pytest.approx(0.2) and line.measured == "0.2 m·s" and line.passed
    slow = {"a": {**RUNS["a"], "ts": 0.2}}
    assert score_item(item, exercise, sub, slow, BASELINE).lines[0].value == pytest.approx(0.4)


def test_beats_at_exactly_its_limit_passes_and_names_a_plain_comparison(tmp_path, exercise):
    """0.04 m against kanayama's 0.02 m × 2: equal to the limit, which is allowed (≤); with factor 1 the
    requirement names the controller alone."""
    from workbench.exercise import Beats
    from workbench.grading.rubric import score_item

    sub = submission(tmp_path, exercise, SOLUTION)
    twice = Beats(check="beats", controller="kanayama", metric="mean_error", factor=2.0, points=1, scenarios=["a"])
    (line,) = score_item(twice, exercise, sub, {"a": run(0.04)}, {("kanayama", "a"): run(0.02)}).lines
    assert line.passed and line.required == "≤ 0.04 m (kanayama × 2)"
    once = Beats(check="beats", controller="kanayama", metric="mean_error", points=1, scenarios=["a"])
    (line,) = score_item(once, exercise, sub, {"a": run(0.04)}, {("kanayama", "a"): run(0.04)}).lines
    assert line.passed and line.required == "≤ 0.04 m (kanayama)"


def test_hidden_lines_keep_the_numbers_for_the_teacher_only(tmp_path):
    """A hidden scenario's line shows the student only its alias and verdict; the teacher's fields
    (real name, value, requirement) are kept. A visible line carries all of them."""
    folder = tmp_path / "ex"
    folder.mkdir()
    (folder / "starter.toml").write_text(SOLUTION, encoding="utf-8")
    (folder / "exercise.toml").write_text(
        '[exercise]\nname = "hid"\ntitle = "Hidden"\nsolution = "starter.toml"\n'
        f'[[scenarios]]\nname = "a"\nfile = "{FIGURE8}"\n[[scenarios]]\nname = "b"\nfile = "{FIGURE8}"\nhidden = true\n'
        + _item(0, "metric", 1, metric="mean_error", max=0.05), encoding="utf-8")
    ex = load_exercise(folder)
    (item,) = score(ex, submission(tmp_path, ex, SOLUTION), RUNS, BASELINE)
    visible, hidden = item.lines
    assert (visible.scenario, visible.name, visible.measured, visible.required, visible.threshold) == (
        "a", "a", "0.04 m", "≤ 0.05 m", "≤ 0.05 m") and visible.value == pytest.approx(0.04)
    assert (hidden.scenario, hidden.measured, hidden.required) == ("hidden scenario 1", "", "")
    assert (hidden.name, hidden.threshold, hidden.passed) == ("b", "≤ 0.05 m", False) and hidden.value == pytest.approx(0.06)
