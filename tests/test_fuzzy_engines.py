"""The scikit-fuzzy path gives the library's own result; the fast engine agrees with it on
thousands of random and edge inputs for every shipped rule base and every operator."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from workbench.fuzzy.build import SkfuzzyEngine, ordered_control_system, skfuzzy_rules
from workbench.fuzzy.definition import RuleBase, load, loads
from workbench.fuzzy.fast import FastEngine
from workbench.fuzzy.inference import compile_systems, evaluate, evaluate_many
from workbench.fuzzy.verify import compare, sample_inputs

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "rulebases").glob("*.toml"))
OPERATORS = (ROOT / "tests" / "data" / "fuzzy" / "operators.toml").read_text()


def library_outputs(rb: RuleBase, values: dict[str, float]) -> dict[str, float]:
    """What plain scikit-fuzzy gives: ControlSystem(rules) with addrule, default simulation."""
    import skfuzzy.control as ctrl

    out = {}
    for output in rb.outputs:
        sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(skfuzzy_rules(rb, output)))
        for a in sim.ctrl.antecedents:
            sim.input[a.label] = values[a.label]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            sim.compute()
        out[output] = float(sim.output.get(output, math.nan))
    return out


def operator_variant(and_: str, or_: str, aggregation: str, defuzz: str) -> RuleBase:
    text = (OPERATORS.replace('and = "min"', f'and = "{and_}"').replace('or = "max"', f'or = "{or_}"')
            .replace('aggregation = "max"', f'aggregation = "{aggregation}"')
            .replace('defuzzification = "centroid"', f'defuzzification = "{defuzz}"'))
    return loads(text, "operators.toml")


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_skfuzzy_path_equals_plain_library(path: Path) -> None:
    rb = load(path)
    engine = SkfuzzyEngine(rb)
    for values in sample_inputs(rb, 25, seed=3)[:40]:
        ours = engine.evaluate(values)
        lib = library_outputs(rb, values)
        for o in rb.outputs:
            assert (math.isnan(ours[o]) and math.isnan(lib[o])) or ours[o] == lib[o], (o, values)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_stored_rule_order_is_the_librarys_order(path: Path) -> None:
    import skfuzzy.control as ctrl
    from skfuzzy.control.controlsystem import RuleOrderGenerator

    rb = load(path)
    for output in rb.outputs:
        rules = skfuzzy_rules(rb, output)
        ours = [r.label for r in ordered_control_system(rules).rules]
        lib = [r.label for r in RuleOrderGenerator(ctrl.ControlSystem(rules))]
        assert ours == lib == [r.label for r in rules]


def test_rule_labels_are_deterministic() -> None:
    rb = load(ROOT / "rulebases" / "paper.toml")
    assert [r.label for r in skfuzzy_rules(rb, "v")] == [f"rule_{i}" for i in range(1, 8)]
    assert [r.label for r in skfuzzy_rules(rb, "omega")] == [f"rule_{i}" for i in range(8, 15)]


def test_deprecation_warning_is_suppressed_and_changes_nothing() -> None:
    rb = load(ROOT / "rulebases" / "paper.toml")
    engine = SkfuzzyEngine(rb)
    values = {"range_error": 0.03, "heading_error": -0.4}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ours = engine.evaluate(values)
    assert ours == library_outputs(rb, values)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_exact_evaluator_reproduces_skfuzzy(path: Path) -> None:
    result = compare(load(path), n_random=1500, seed=1, tables=False)
    for o, r in result.items():
        assert r["fired_mismatch"] == 0
        assert r["relative"] < 1e-12, (o, r)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_fast_engine_agrees_with_skfuzzy_within_table_bound(path: Path) -> None:
    result = compare(load(path), n_random=2000, seed=2)
    for o, r in result.items():
        assert r["points"] > 2000 and r["fired_mismatch"] == 0
        assert r["max_abs"] <= 1.5 * r["table_bound"] + 1e-12, (o, r)
        assert r["relative"] < 0.01, (o, r)


VARIANTS = [("min", "max", "max", "centroid"), ("product", "probabilistic_sum", "probabilistic_sum", "centroid"),
            ("min", "max", "sum", "centroid"), ("product", "max", "max", "bisector"),
            ("min", "probabilistic_sum", "max", "mom"), ("min", "max", "max", "som"), ("min", "max", "max", "lom")]


@pytest.mark.parametrize("variant", VARIANTS, ids=["-".join(v) for v in VARIANTS])
def test_every_operator_matches_skfuzzy(variant: tuple[str, str, str, str]) -> None:
    rb = operator_variant(*variant)
    result = compare(rb, n_random=300, seed=4, tables=False)["u"]
    assert result["fired_mismatch"] == 0 and result["relative"] < 1e-12, result


def test_vectorised_evaluation_equals_pointwise() -> None:
    for system in compile_systems(load(ROOT / "rulebases" / "coupled.toml")):
        rng = np.random.default_rng(5)
        pts = [rng.uniform(u[0] - 0.2, u[-1] + 0.2, 500) for u in system.in_universe]
        many = evaluate_many(system, pts)
        one = np.array([evaluate(system, [p[k] for p in pts])[0] for k in range(500)])
        np.testing.assert_allclose(many, one, rtol=0, atol=1e-12)


HOLE = OPERATORS.replace('[[rules]]\nif = { e3 = "Z" }\nthen = { u = "Z" }\n', "").replace(
    '[[rules]]\nif = { e1 = "not W" }\nthen = { u = "U" }\nweight = 0.5\n', "").replace(
    'if = { e1 = "Z", e3 = "not P" }', 'if = { e1 = "Z", e3 = "N" }').replace(
    'terms.Z = { shape = "gaussmf", params = [0.0, 0.3] }', 'terms.Z = { shape = "trimf", params = [-0.2, 0.0, 0.2] }').replace(
    'terms.N = { shape = "zmf", params = [-0.8, 0.0] }', 'terms.N = { shape = "trimf", params = [-1.0, -1.0, -0.5] }').replace(
    'terms.P = { shape = "smf", params = [0.0, 0.8] }', 'terms.P = { shape = "trimf", params = [0.5, 1.0, 1.0] }').replace(
    'terms.P = { shape = "sigmf", params = [1.0, 4.0] }', 'terms.P = { shape = "trimf", params = [1.0, 3.0, 3.0] }')


def test_no_rule_fired_is_detected_by_both_engines() -> None:
    rb = loads(HOLE, "hole.toml")
    values = {"e1": 0.3, "e3": -2.5}  # between e1 terms Z and P; e1 P or e3 P is 0 too
    assert math.isnan(SkfuzzyEngine(rb).evaluate(values)["u"])
    assert math.isnan(FastEngine(rb).evaluate(values)["u"])
    assert not math.isnan(FastEngine(rb).evaluate({"e1": 0.0, "e3": -2.5})["u"])


def test_product_implication_is_refused_by_skfuzzy_with_a_located_message() -> None:
    from workbench.errors import InputError

    rb = loads(OPERATORS.replace('implication = "min"', 'implication = "product"'), "op.toml")
    with pytest.raises(InputError, match="op.toml: inference.implication: scikit-fuzzy 0.5.0 has only min implication"):
        SkfuzzyEngine(rb, "op.toml")
    assert math.isfinite(FastEngine(rb).evaluate({"e1": 0.1, "e3": 0.2})["u"])
