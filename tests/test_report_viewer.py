"""The rule and surface viewer in headless Chromium: for Mamdani and Sugeno systems with one, two
and three inputs, hedges and every operator family, the values the page computes from its sliders
equal what ``workbench eval`` prints for the same inputs (memberships and firing to 1e-12; the
crisp value from the lookup table within the table's bound, the page's exact inference to 1e-9
of the output range)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tests.browser import browser_page
from tests.conftest import ROOT, run_cli

pytestmark = pytest.mark.filterwarnings("ignore:.*old rule-base form")

OPERATORS = (ROOT / "tests" / "data" / "fuzzy" / "operators.toml").read_text(encoding="utf-8")

THREE = """
name = "three inputs, hedges"
[inference]
and = "product"
or = "probabilistic_sum"
implication = "product"
aggregation = "sum"
defuzzification = "bisector"
resolution = 61
[inputs.a]
universe = [0.0, 1.0]
terms.low = { shape = "trimf", params = [0.0, 0.0, 1.0] }
terms.high = { shape = "trimf", params = [0.0, 1.0, 1.0] }
[inputs.b]
universe = [-2.0, 2.0]
terms.neg = { shape = "zmf", params = [-2.0, 1.0] }
terms.pos = { shape = "smf", params = [-1.0, 2.0] }
[inputs.c]
universe = [0.0, 10.0]
unit = "s"
terms.short = { shape = "gaussmf", params = [2.0, 2.0] }
terms.long = { shape = "gbellmf", params = [3.0, 2.0, 9.0] }
[outputs.y]
universe = [0.0, 5.0]
terms.small = { shape = "trimf", params = [0.0, 0.0, 2.5] }
terms.mid = { shape = "gaussmf", params = [2.5, 0.8] }
terms.big = { shape = "trapmf", params = [2.5, 4.0, 5.0, 5.0] }
[[rules]]
if = { a = "very low", b = "neg", c = "short" }
then = { y = "small" }
[[rules]]
if = { a = "somewhat high", c = "not very long" }
then = { y = "mid" }
weight = 0.6
[[rules]]
if = { a = "extremely high", b = "more_or_less pos", c = "long" }
join = "or"
then = { y = "big" }
[[rules]]
if = { b = "pos" }
then = { y = "mid" }
"""


# No rule fires for 3 < x < 7 (whatever y is): the lookup table has NaN cells there, written as
# null in the page; the page must give "no rule fired" where eval gives NaN, and values elsewhere.
HOLE = """
name = "hole"
[inputs.x]
universe = [0.0, 10.0]
terms.low = { shape = "trimf", params = [0.0, 0.0, 3.0] }
terms.high = { shape = "trimf", params = [7.0, 10.0, 10.0] }
[inputs.y]
universe = [0.0, 1.0]
terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }
[outputs.z]
universe = [0.0, 1.0]
terms.small = { shape = "trimf", params = [0.0, 0.0, 0.5] }
terms.big = { shape = "trimf", params = [0.5, 1.0, 1.0] }
[[rules]]
if = { x = "low", y = "any" }
then = { z = "small" }
[[rules]]
if = { x = "high", y = "any" }
then = { z = "big" }
"""


def _operators(and_: str, or_: str, implication: str, aggregation: str, defuzz: str) -> str:
    return (OPERATORS.replace('and = "min"', f'and = "{and_}"').replace('or = "max"', f'or = "{or_}"')
            .replace('implication = "min"', f'implication = "{implication}"')
            .replace('aggregation = "max"', f'aggregation = "{aggregation}"')
            .replace('defuzzification = "centroid"', f'defuzzification = "{defuzz}"'))


CASES = {
    "paper": (ROOT / "rulebases" / "paper.toml", None),
    "tipping": (ROOT / "rulebases" / "examples" / "tipping.toml", None),
    "tipper_fis": (ROOT / "rulebases" / "examples" / "tipper.fis", None),
    "sugeno": (ROOT / "rulebases" / "examples" / "tipper_sugeno.toml", None),
    "every_shape_fis": (ROOT / "tests" / "data" / "fuzzy" / "every_shape.fis", None),
    "three_inputs_hedges": (None, THREE),
    "no_rule_fires_inside": (None, HOLE),
    "ops_bisector": (None, _operators("product", "probabilistic_sum", "min", "sum", "bisector")),
    "ops_mom": (None, _operators("bounded_difference", "bounded_sum", "product", "probabilistic_sum", "mom")),
    "ops_som": (None, _operators("min", "max", "min", "max", "som")),
    "ops_lom": (None, _operators("product", "max", "product", "max", "lom")),
}


def _points(fs, n: int, seed: int) -> pd.DataFrame:
    """Random points inside the universes, plus both ends of each and one point outside (clipped)."""
    rng = np.random.default_rng(seed)
    cols = {}
    for name, v in fs.inputs.items():
        lo, hi = float(v.universe[0]), float(v.universe[1])
        cols[name] = np.concatenate([[lo, hi, hi + 0.5 * (hi - lo)], rng.uniform(lo, hi, n)])
    return pd.DataFrame(cols)


def _missing(v) -> bool:
    """No value: NaN (as Playwright passes it) or null."""
    return v is None or v != v


@pytest.mark.parametrize("case", sorted(CASES))
def test_viewer_sliders_give_what_workbench_eval_gives(case, tmp_path):
    from workbench.fuzzy.io import load
    from workbench.report.viewer import viewer_page

    path, text = CASES[case]
    if path is None:
        path = tmp_path / f"{case}.toml"
        path.write_text(text, encoding="utf-8")
    fs = load(path)
    page_file = tmp_path / "viewer.html"
    res = run_cli("inspect", str(path), "--html", str(page_file))
    assert res.returncode == 0, res.stderr
    assert page_file.read_text(encoding="utf-8") == viewer_page(fs, str(path))
    points = _points(fs, 14, seed=len(case))
    (tmp_path / "points.csv").write_text(points.to_csv(index=False, float_format="%.17g"), encoding="utf-8")
    res = run_cli("eval", str(path), "--points", str(tmp_path / "points.csv"), "--out", str(tmp_path / "eval.csv"), "--firing")
    assert res.returncode == 0, res.stderr
    expected = pd.read_csv(tmp_path / "eval.csv")
    with browser_page() as page:
        page.goto(page_file.as_uri())
        got = page.evaluate("""(rows) => { const v = document.querySelector('.wb-viewer').wbViewer;
            return rows.map(r => { for (const k in r) v.set(k, r[k]); return v.state(); }); }""",
                            points.to_dict("records"))
        # one point through the page's own controls: type into each number box
        first = points.iloc[3]
        for name in fs.inputs:
            box = page.get_by_label(f"{name} value", exact=True)
            box.fill(repr(float(first[name])))
            box.press("Enter")
        typed = page.evaluate("document.querySelector('.wb-viewer').wbViewer.state()")
        shown = page.locator(".wb-crisp").all_inner_texts()
        assert not page.errors, page.errors
    assert typed["inputs"] == pytest.approx([float(first[n]) for n in fs.inputs], abs=0, rel=1e-15)
    assert typed["outputs"] == got[3]["outputs"]
    assert len(shown) == len(fs.outputs)
    for i, state in enumerate(got):
        row = expected.iloc[i]
        for label, act in state["firing"].items():
            assert act == pytest.approx(row[f"firing:{label}"], abs=1e-12), (case, i, label)
        for name, out in state["outputs"].items():
            o = fs.outputs[name]
            span = float(o.universe[1] - o.universe[0])
            want = row[name]
            if not np.isfinite(want):
                assert _missing(out["crisp"]) and _missing(out["exact"]), (case, i, name, out)   # "no rule fired"
                continue
            assert out["exact"] == pytest.approx(want, abs=1e-9 * span), (case, i, name)
            assert abs(out["crisp"] - want) <= out["bound"] + 1e-9 * span, (case, i, name, out)
            if out["table"] is not None:
                assert out["crisp"] == out["table"]
    # the memberships shown are the rule base's own terms at the clipped input
    from workbench.controllers.binding import angle_inputs
    from workbench.fuzzy.inspection import wrap_angle
    from workbench.fuzzy.membership import sample

    angles = angle_inputs(fs)
    for i, state in enumerate(got[:4]):
        for j, (name, v) in enumerate(fs.inputs.items()):
            given = float(points.iloc[i][name])
            x = wrap_angle(given) if name in angles else given      # eval wraps angle inputs, clips the others
            assert state["inputs"][j] == x
            x = min(max(x, v.universe[0]), v.universe[1])
            for term, mu in state["degrees"][name].items():
                t = v.terms[term]
                if fs.type == "sugeno":
                    want = float(sample(t.shape, t.params, np.array([x]))[0])
                else:
                    want = float(np.interp(x, fs.sampled(name), sample(t.shape, t.params, fs.sampled(name))))
                assert mu == pytest.approx(want, abs=1e-12), (case, name, term)


def test_surface_viewer_draws_the_table_and_marks_the_current_point(tmp_path):
    """Two-input tipping: the surface is over quality × service from the lookup table, and its values
    are the page's crisp values at the grid points; the third input of a three-input system sits at
    its slider value."""
    from workbench.fuzzy.io import load
    from workbench.report.viewer import write_viewer_page

    fs = load(ROOT / "rulebases" / "examples" / "tipping.toml")
    write_viewer_page(fs, "tipping.toml", tmp_path / "tip.html")
    with browser_page() as page:
        page.goto((tmp_path / "tip.html").as_uri())
        page.evaluate("(() => { const v = document.querySelector('.wb-viewer').wbViewer; v.set('quality', 6.5); v.set('service', 9.8); })()")
        state = page.evaluate("document.querySelector('.wb-viewer').wbViewer.state()")
        shown = page.locator(".wb-crisp").inner_text()
        page.locator(".wb-surface").screenshot(path=str(tmp_path / "surface.png"))
        assert not page.errors, page.errors
    assert state["surface"] == {"output": "tip", "x": "quality", "y": "service", "n": 81, "point": None}
    assert state["outputs"]["tip"]["exact"] == pytest.approx(19.847607361963192, abs=1e-9)   # the tutorial's number
    assert "tip = 19.8" in shown
    from PIL import Image

    img = np.asarray(Image.open(tmp_path / "surface.png").convert("RGB"), dtype=int)
    assert (img.max(axis=(0, 1)) - img.min(axis=(0, 1))).min() > 100      # a coloured surface, not a blank box

    three = tmp_path / "three.toml"
    three.write_text(THREE, encoding="utf-8")
    write_viewer_page(load(three), "three.toml", tmp_path / "three.html")
    with browser_page() as page:
        page.goto((tmp_path / "three.html").as_uri())
        z = page.evaluate("""(() => { const v = document.querySelector('.wb-viewer').wbViewer; v.set('c', 7.25);
            const s = v.state(); return [s.surface, v.model.crisp(0, [0.25, -1.0, 7.25])]; })()""")
        assert not page.errors, page.errors
    assert z[0]["x"] == "a" and z[0]["y"] == "b" and z[0]["n"] == 41
    want = load(three).evaluate(a=0.25, b=-1.0, c=7.25)["y"]
    assert z[1] == pytest.approx(want, abs=1e-9)


def test_report_page_has_a_viewer_per_rule_base(tmp_path):
    """A report with a fuzzy controller embeds the viewer of its rule base (and no network use)."""
    from workbench.report.build import build_report

    (tmp_path / "line.toml").write_text('[trajectory]\nname = "line"\nspeed = 0.2\n[simulation]\nts = 0.1\nduration = 3.0\n'
                                        '[initial]\npose = [0.0, -0.2, 0.0]\n', encoding="utf-8")
    spec = tmp_path / "spec.toml"
    spec.write_text('[report]\nscenarios = ["line.toml"]\nfigures = ["membership"]\ntables = ["metrics"]\n'
                    f'[[controllers]]\ntype = "fuzzy"\nrulebase = "{(ROOT / "rulebases" / "paper.toml").as_posix()}"\n',
                    encoding="utf-8")
    build_report(spec, tmp_path / "rep")
    page_text = (tmp_path / "rep" / "report.html").read_text(encoding="utf-8")
    assert page_text.count('class="wb-viewer"') == 1 and page_text.count('class="wb-player"') == 1
    assert "http://" not in page_text and "https://" not in page_text
    md = (tmp_path / "rep" / "report.md").read_text(encoding="utf-8")
    assert "@@widget" not in md and "rule and surface viewer of `paper`" in md
    with browser_page() as page:
        requests = []
        page.on("request", lambda r: requests.append(r.url))
        page.goto((tmp_path / "rep" / "report.html").as_uri())
        n = page.evaluate("document.querySelectorAll('.wb-viewer canvas').length")
        assert not page.errors, page.errors
    assert n >= 4
    assert all(u.startswith(("file:", "data:")) for u in requests), requests


def test_grading_feedback_page_has_the_students_rule_base_viewer(tmp_path):
    """Each valid submission's feedback.html has the viewer of the rule base handed in, working in
    the page and giving what `workbench eval` gives for that file; an empty submission has none."""
    from workbench.fuzzy.io import load

    (tmp_path / "class").mkdir()
    (tmp_path / "class" / "empty.toml").write_text("")
    solution = ROOT / "exercises" / "range_lag" / "teacher" / "solution.toml"
    res = run_cli("grade", "tests/data/grade", str(solution), str(tmp_path / "class"), "--out", str(tmp_path / "out"))
    assert res.returncode == 0, res.stderr
    pages = {p.parent.name: p for p in (tmp_path / "out" / "submissions").glob("*/feedback.html")}
    good = [p for name, p in pages.items() if "solution" in name][0]
    empty = [p for name, p in pages.items() if "empty" in name][0]
    assert 'class="wb-viewer"' in good.read_text() and 'class="wb-viewer"' not in empty.read_text()
    assert "@@widget" not in (good.parent / "feedback.md").read_text()
    fs = load(solution)
    x = {n: 0.3 * v.universe[0] + 0.7 * v.universe[1] for n, v in fs.inputs.items()}
    with browser_page() as page:
        page.goto(good.as_uri())
        got = page.evaluate("""(x) => { const v = document.querySelector('.wb-viewer').wbViewer;
            for (const k in x) v.set(k, x[k]); return v.state().outputs; }""", x)
        assert not page.errors, page.errors
    want = fs.evaluate(x)
    for name, out in got.items():
        span = float(fs.outputs[name].universe[1] - fs.outputs[name].universe[0])
        assert out["exact"] == pytest.approx(float(want[name]), abs=1e-9 * span)


def test_both_axes_of_a_two_input_surface_have_tick_values(tmp_path):
    """rulebases/coupled.toml: v over range_error ∈ [0, 1] m × heading_error ∈ [−π, π] rad; each
    axis has at least three ticks, all inside its universe, evenly spaced by 1, 2 or 5 × 10^k."""
    from workbench.fuzzy.io import load
    from workbench.report.viewer import write_viewer_page

    write_viewer_page(load(ROOT / "rulebases" / "coupled.toml"), "coupled.toml", tmp_path / "c.html")
    with browser_page() as page:
        page.goto((tmp_path / "c.html").as_uri())
        ticks = page.evaluate("document.querySelector('.wb-viewer').wbViewer.surfaceTicks")
        assert not page.errors, page.errors
    for axis, (lo, hi) in (("x", (0.0, 1.0)), ("y", (-np.pi, np.pi))):
        t = np.asarray(ticks[axis])
        assert len(t) >= 3 and t.min() >= lo - 1e-9 and t.max() <= hi + 1e-9, (axis, t)
        step = np.diff(t)
        assert np.allclose(step, step[0])
        mantissa = step[0] / 10 ** np.floor(np.log10(step[0]))
        assert min(abs(mantissa - m) for m in (1, 2, 5)) < 1e-9, (axis, step[0])
    assert 0.0 in list(ticks["y"]) and ticks["x"][0] == 0.0 and ticks["x"][-1] == 1.0
