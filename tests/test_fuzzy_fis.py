"""MATLAB .fis interchange: every shape in MATLAB's parameter order, several outputs, NOT, weights,
OR, CRLF and quoted names evaluate like the system built by hand in scikit-fuzzy; Sugeno like a
hand computation; round trips both ways; broken files and what .fis cannot hold give located
messages, and nothing is written."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT, run_cli
from workbench.controllers.binding import check_file
from workbench.errors import InputError
from workbench.fuzzy.fis import dumps_fis, loads_fis
from workbench.fuzzy.io import dumps, load, loads

DATA = ROOT / "tests" / "data" / "fuzzy"
TOML = sorted((ROOT / "rulebases").rglob("*.toml"))
FIS = [DATA / "steer.fis", DATA / "every_shape.fis", *sorted((ROOT / "rulebases" / "examples").glob("*.fis"))]


@pytest.mark.parametrize("path", TOML, ids=[p.name for p in TOML])
def test_toml_fis_toml_round_trip_keeps_what_fis_holds(path: Path) -> None:
    rb = load(path)
    back = loads_fis(dumps_fis(rb), "x.fis")
    assert [(r.if_, r.then, r.join, r.weight) for r in back.rules] == [(r.if_, r.then, r.join, r.weight) for r in rb.rules]
    assert (back.type, back.inference.and_, back.inference.or_, back.defuzzification) == (
        rb.type, rb.inference.and_, rb.inference.or_, rb.defuzzification)
    for group, other in ((rb.inputs, back.inputs), (rb.outputs, back.outputs)):
        for name, var in group.items():
            assert other[name].universe == var.universe and other[name].terms == var.terms


@pytest.mark.parametrize("path", FIS, ids=[p.name for p in FIS])
def test_fis_toml_fis_round_trip_is_textually_stable(path: Path) -> None:
    rb = load(path)
    again = loads(dumps(rb), "x.toml")
    assert again == rb
    assert dumps_fis(loads_fis(dumps_fis(again), "a.fis")) == dumps_fis(rb)


def test_every_shape_fis_reads_matlab_order_crlf_and_quoted_names() -> None:
    rb = load(DATA / "every_shape.fis")
    assert b"\r\n" in (DATA / "every_shape.fis").read_bytes()
    assert list(rb.inputs) == ["speed error", "heading"] and list(rb.outputs) == ["steer cmd", "brake"]
    se, hd = rb.inputs["speed error"].terms, rb.inputs["heading"].terms
    assert se["left"].params == [-0.3, -8.0]                     # sigmf [a c] -> [c a]
    assert se["zero"].params == [0.0, 0.2]                       # gaussmf [sigma c] -> [c sigma]
    assert se["right"].params == [0.1, 8.0, 0.7, 8.0]            # dsigmf [a1 c1 a2 c2] -> [c1 a1 c2 a2]
    assert hd["pos"].params == [0.5, 8.0, 2.5, -8.0]             # psigmf likewise
    assert rb.outputs["steer cmd"].terms["Z"].params == [-0.5, 0.5, 0.5, 0.5]   # gauss2mf
    r = rb.rules
    assert r[2].join == "or" and r[2].weight == 0.8 and r[2].then == {"steer cmd": "P", "brake": "on"}
    assert r[3].if_ == {"speed error": "not zero", "heading": "mid"} and r[5].if_["heading"] == "not band"
    assert (rb.inference.and_, rb.inference.or_) == ("product", "probabilistic_sum")
    assert {t.shape for v in (*rb.inputs.values(), *rb.outputs.values()) for t in v.terms.values()} == {
        "trimf", "trapmf", "gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf", "psigmf", "pimf", "smf", "zmf"}


def hand_built_every_shape(res: int):
    """The system of every_shape.fis built directly in scikit-fuzzy from MATLAB's parameters
    (mapping from REFERENCE.md), one ControlSystem with both outputs."""
    import skfuzzy as fuzz
    import skfuzzy.control as ctrl

    se = ctrl.Antecedent(np.linspace(-1, 1, res), "speed error")
    hd = ctrl.Antecedent(np.linspace(-3, 3, res), "heading")
    st = ctrl.Consequent(np.linspace(-5, 5, res), "steer cmd")
    br = ctrl.Consequent(np.linspace(0, 1, res), "brake")
    u = se.universe
    se["far left"] = fuzz.zmf(u, -0.8, 0)
    se["left"] = fuzz.sigmf(u, -0.3, -8)               # MATLAB sigmf [a=-8 c=-0.3]
    se["zero"] = fuzz.gaussmf(u, 0, 0.2)               # MATLAB gaussmf [sigma=0.2 c=0]
    se["right"] = fuzz.dsigmf(u, 0.1, 8, 0.7, 8)       # MATLAB dsigmf [8 0.1 8 0.7]
    se["far right"] = fuzz.smf(u, 0, 0.8)
    v = hd.universe
    hd["neg"] = fuzz.trapmf(v, [-3, -3, -1, 0])
    hd["mid"] = fuzz.gbellmf(v, 0.8, 2, 0)
    hd["pos"] = fuzz.psigmf(v, 0.5, 8, 2.5, -8)        # MATLAB psigmf [8 0.5 -8 2.5]
    hd["band"] = fuzz.pimf(v, -2, -1, 1, 2)
    st["N"] = fuzz.trimf(st.universe, [-5, -5, 0])
    st["Z"] = fuzz.gauss2mf(st.universe, -0.5, 0.5, 0.5, 0.5)   # MATLAB [s1=0.5 c1=-0.5 s2=0.5 c2=0.5]
    st["P"] = fuzz.trimf(st.universe, [0, 5, 5])
    br["off"] = fuzz.zmf(br.universe, 0, 0.5)
    br["on"] = fuzz.smf(br.universe, 0.3, 1)
    kw = {"and_func": np.multiply, "or_func": lambda a, b: a + b - a * b}
    rules = [ctrl.Rule(se["far left"] & hd["neg"], (st["N"], br["off"]), **kw),
             ctrl.Rule(se["zero"], st["Z"], **kw),
             ctrl.Rule(se["far right"] | hd["pos"], (st["P"] % 0.8, br["on"] % 0.8), **kw),
             ctrl.Rule(~se["zero"] & hd["mid"], st["Z"] % 0.5, **kw),
             ctrl.Rule(se["left"] | hd["band"], br["on"], **kw),
             ctrl.Rule(se["right"] & ~hd["band"], (st["P"] % 0.6, br["off"] % 0.6), **kw)]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


@pytest.mark.parametrize("engine", ["exact", "skfuzzy"])
def test_imported_fis_evaluates_like_skfuzzy_built_by_hand(engine: str) -> None:
    rb = load(DATA / "every_shape.fis")
    sim = hand_built_every_shape(rb.inference.resolution)
    eng = rb.engine(engine)
    rng = np.random.default_rng(0)
    for _ in range(150):
        x = {"speed error": float(rng.uniform(-1, 1)), "heading": float(rng.uniform(-3, 3))}
        sim.input["speed error"], sim.input["heading"] = x["speed error"], x["heading"]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            sim.compute()
        ours = eng.evaluate(x)
        for out in ("steer cmd", "brake"):
            assert math.isclose(ours[out], sim.output[out], rel_tol=0, abs_tol=1e-12), (out, x)


def sugeno_by_hand(service: np.ndarray, food: np.ndarray) -> np.ndarray:
    """tipper_sugeno written out in NumPy: gaussian and trapezoid memberships from their formulas,
    max for OR, the weighted average of constant and linear consequents."""
    g = lambda x, c: np.exp(-((x - c) ** 2) / (2 * 1.5 ** 2))           # noqa: E731
    rancid = np.clip(np.minimum(1.0, (3.0 - food) / 2.0), 0.0, 1.0)     # trapmf [0 0 1 3]
    delicious = np.clip(np.minimum((food - 7.0) / 2.0, 1.0), 0.0, 1.0)  # trapmf [7 9 10 10]
    w = [np.maximum(g(service, 0), rancid), g(service, 5), np.maximum(g(service, 10), delicious)]
    z = [np.full_like(service, 5.0), 0.5 * service + 0.5 * food + 10.0, np.full_like(service, 25.0)]
    return sum(wi * zi for wi, zi in zip(w, z)) / sum(w)


@pytest.mark.parametrize("name", ["tipper_sugeno.fis", "tipper_sugeno.toml"])
def test_sugeno_equals_a_hand_computation(name: str) -> None:
    rb = load(ROOT / "rulebases" / "examples" / name)
    rng = np.random.default_rng(1)
    s, f = rng.uniform(0, 10, 2000), rng.uniform(0, 10, 2000)
    np.testing.assert_allclose(rb.evaluate(service=s, food=f)["tip"], sugeno_by_hand(s, f), rtol=0, atol=1e-12)
    assert math.isclose(rb.evaluate(service=2.0, food=1.0)["tip"], 5.774830268, abs_tol=1e-9)   # the file's comment


def test_sugeno_wtsum_and_first_order_by_hand(tmp_path: Path) -> None:
    text = (ROOT / "rulebases" / "examples" / "tipper_sugeno.fis").read_text().replace("wtaver", "wtsum")
    rb = loads_fis(text, "s.fis")
    s, f = np.array([2.0, 7.5]), np.array([1.0, 8.0])
    g = lambda x, c: np.exp(-((x - c) ** 2) / 4.5)                       # noqa: E731
    rancid = np.clip(np.minimum(1.0, (3.0 - f) / 2.0), 0.0, 1.0)
    delicious = np.clip(np.minimum((f - 7.0) / 2.0, 1.0), 0.0, 1.0)
    expected = np.maximum(g(s, 0), rancid) * 5 + g(s, 5) * (0.5 * s + 0.5 * f + 10) + np.maximum(g(s, 10), delicious) * 25
    np.testing.assert_allclose(rb.evaluate(service=s, food=f)["tip"], expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name, expected", [
    ("bad_sugeno.fis", "unknown membership shape 'trimf'"),
    ("bad_truncated.fis", "[Output1]: missing section (file truncated?)"),
    ("bad_shape.fis", "line 27: unknown membership shape 'fancymf'"),
    ("bad_rule_index.fis", "line 40: output 1 ('omega') term index 4 is out of range 1..3"),
])
def test_broken_fis_gives_located_message(name: str, expected: str) -> None:
    with pytest.raises(InputError) as exc:
        check_file(DATA / name)
    msgs = [str(p) for p in exc.value.problems]
    assert any(m.startswith(str(DATA / name)) and expected in m for m in msgs), msgs


def test_duplicate_mf_names_are_named_at_their_line(tmp_path: Path) -> None:
    """Issue 10: not the misleading 'term index 3 is out of range 1..2'."""
    text = (DATA / "steer.fis").read_text().replace("MF3='P':'sigmf'", "MF3='Z':'sigmf'")
    with pytest.raises(InputError) as exc:
        loads_fis(text, "dup.fis")
    msgs = [str(p) for p in exc.value.problems]
    assert any("dup.fis: line 20: MF3 of Input1 'e2' repeats the term name 'Z' of line 19" in m for m in msgs), msgs
    assert not any("out of range" in m for m in msgs)


@pytest.mark.parametrize("old, new, expected", [
    ("Name='steer'", "Name='pa\x00per'", "line 2: name 'pa\\x00per' must not contain control characters"),
    ("Name='e2'", "Name='e\x1b2'", "must not contain control characters (found U+001B)"),
    ("MF1='N':'trimf'", "MF1='N\x00':'trimf'", "term name 'N\\x00' must not contain control characters"),
    ("NumRules=4", "NumRules=100000", "line 7: NumRules=100000 is more than the 20000 a rule base may have"),
])
def test_hostile_fis_names_and_sizes_are_refused(old: str, new: str, expected: str) -> None:
    with pytest.raises(InputError) as exc:
        loads_fis((DATA / "steer.fis").read_text().replace(old, new, 1), "h.fis")
    assert any(expected in str(p) for p in exc.value.problems), [str(p) for p in exc.value.problems]


def test_many_rules_check_and_repeated_warnings_are_summarised(tmp_path: Path) -> None:
    """20 000 rules (the limit) check at once, with their duplicate warnings summarised; no time is asserted."""
    head = (DATA / "steer.fis").read_text().split("[Rules]")[0].replace("NumRules=4", "NumRules=20000")
    path = tmp_path / "many.fis"
    path.write_text(head + "[Rules]\n" + "1 1, 1 (1) : 1\n" * 20000)
    warned = [str(w) for w in check_file(path)]
    assert any("… and 19994 more duplicate rules" in w for w in warned), warned
    assert len(warned) < 30


def test_fis_rule_count_mismatch_is_reported(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"\[Rules\]: NumRules=5 but 4 rule lines \(file truncated\?\)"):
        loads_fis((DATA / "steer.fis").read_text().replace("NumRules=4", "NumRules=5"), "s.fis")


@pytest.mark.parametrize("edit, expected", [
    (lambda t: t.replace("[inputs.range_error]", '[inputs."range error ☃"]').replace("{ range_error =", '{ "range error ☃" =')
     .replace("inputs = {range_error", 'inputs = {"range error ☃"'),
     "inputs.range error ☃: .fis cannot hold the name 'range error ☃': it is not printable ASCII"),
    (lambda t: t.replace('if = { range_error = "VN" }', 'if = { range_error = "very VN" }'),
     "rules[1].if.range_error: .fis holds no hedges but NOT: 'very VN'"),
    (lambda t: t.replace('or = "max"', 'or = "bounded_sum"'), "inference.or: .fis (MATLAB) has no 'bounded_sum'"),
])
def test_convert_refuses_what_fis_cannot_hold_before_writing(tmp_path: Path, edit, expected: str) -> None:
    src = tmp_path / "rb.toml"
    src.write_text(edit((ROOT / "rulebases" / "paper.toml").read_text()))
    out = tmp_path / "out" / "rb.fis"
    res = run_cli("convert", str(src), str(out))
    assert res.returncode == 2 and expected in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert not out.exists() and not out.parent.exists()


def test_convert_to_a_folder_is_a_located_error(tmp_path: Path) -> None:
    (tmp_path / "adir.toml").mkdir()
    res = run_cli("convert", str(ROOT / "rulebases" / "examples" / "tipper.fis"), str(tmp_path / "adir.toml"))
    assert res.returncode == 2 and "argument OUT: " in res.stderr and "is a folder" in res.stderr, res.stderr
    assert ".tmp" not in res.stderr and list((tmp_path / "adir.toml").iterdir()) == []
