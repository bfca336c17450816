"""The engines against independent truth: the skfuzzy engine gives the library's own result; the
exact engine reproduces scikit-fuzzy for every combination it can express; the fast engine is
the exact engine within its table bound for every combination; hedges and operators follow
their formulas; arrays give what plain scikit-fuzzy gives point by point."""

from __future__ import annotations

import itertools
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.exact import ExactEngine
from workbench.fuzzy.fast import FastEngine
from workbench.fuzzy.io import load, loads
from workbench.fuzzy.operators import AGGREGATIONS, AND_OPS, IMPLICATIONS, MAMDANI_DEFUZZIFIERS, OR_OPS
from workbench.fuzzy.skfuzzy import SkfuzzyEngine, ordered_control_system, skfuzzy_rules
from workbench.fuzzy.verify import compare, sample_inputs

ROOT = Path(__file__).resolve().parents[1]
MAMDANI = [p for p in sorted((ROOT / "rulebases").rglob("*.toml")) if "sugeno" not in p.name]
OPERATORS = (ROOT / "tests" / "data" / "fuzzy" / "operators.toml").read_text()


def library_outputs(rb: RuleBase, values: dict[str, float]) -> dict[str, float]:
    """What plain scikit-fuzzy gives: ControlSystem(rules) with addrule, a default simulation."""
    import skfuzzy.control as ctrl

    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(skfuzzy_rules(rb)))
    for a in sim.ctrl.antecedents:
        sim.input[a.label] = values[a.label]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        sim.compute()
    return {o: float(sim.output.get(o, math.nan)) for o in rb.outputs}


def variant(and_: str, or_: str, implication: str, aggregation: str, defuzz: str, resolution: int = 31) -> RuleBase:
    text = (OPERATORS.replace('and = "min"', f'and = "{and_}"').replace('or = "max"', f'or = "{or_}"')
            .replace('implication = "min"', f'implication = "{implication}"')
            .replace('aggregation = "max"', f'aggregation = "{aggregation}"')
            .replace('defuzzification = "centroid"', f'defuzzification = "{defuzz}"')
            .replace("resolution = 81", f"resolution = {resolution}"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)   # the test file is in the first form on purpose
        return loads(text, "operators.toml")


COMBINATIONS = list(itertools.product(AND_OPS, OR_OPS, IMPLICATIONS, AGGREGATIONS, MAMDANI_DEFUZZIFIERS))


@pytest.mark.parametrize("path", MAMDANI, ids=[p.name for p in MAMDANI])
def test_skfuzzy_engine_equals_plain_library(path: Path) -> None:
    rb = load(path)
    engine = SkfuzzyEngine(rb)
    for values in sample_inputs(rb, 25, seed=3)[:40]:
        ours, lib = engine.evaluate(values), library_outputs(rb, values)
        for o in rb.outputs:
            assert (math.isnan(ours[o]) and math.isnan(lib[o])) or ours[o] == lib[o], (o, values)


@pytest.mark.parametrize("path", MAMDANI, ids=[p.name for p in MAMDANI])
def test_stored_rule_order_is_the_librarys_order(path: Path) -> None:
    import skfuzzy.control as ctrl
    from skfuzzy.control.controlsystem import RuleOrderGenerator

    rules = skfuzzy_rules(load(path))
    ours = [r.label for r in ordered_control_system(rules).rules]
    assert ours == [r.label for r in RuleOrderGenerator(ctrl.ControlSystem(rules))] == [r.label for r in rules]


def test_rule_labels_are_deterministic() -> None:
    rb = load(ROOT / "rulebases" / "paper.toml")
    assert [r.label for r in skfuzzy_rules(rb, "v")] == [f"rule_{i}" for i in range(1, 8)]
    assert [r.label for r in skfuzzy_rules(rb, "omega")] == [f"rule_{i}" for i in range(8, 15)]


def test_deprecation_warning_is_suppressed_and_changes_nothing() -> None:
    rb = load(ROOT / "rulebases" / "paper.toml")
    values = {"range_error": 0.03, "heading_error": -0.4}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ours = SkfuzzyEngine(rb).evaluate(values)
    assert ours == library_outputs(rb, values)


@pytest.mark.parametrize("path", MAMDANI, ids=[p.name for p in MAMDANI])
def test_exact_engine_reproduces_skfuzzy(path: Path) -> None:
    for o, r in compare(load(path), n_random=800, seed=1, engine="exact").items():
        assert r["fired_mismatch"] == 0 and r["relative"] < 1e-12, (o, r)


@pytest.mark.parametrize("combo", [c for c in COMBINATIONS if c[2] == "min"], ids=["-".join(c) for c in COMBINATIONS if c[2] == "min"])
def test_every_expressible_combination_exact_equals_skfuzzy(combo: tuple[str, ...]) -> None:
    rb = variant(*combo)
    r = compare(rb, n_random=20, seed=4, engine="exact")["u"]
    assert r["fired_mismatch"] == 0 and r["relative"] < 1e-12, r


@pytest.mark.parametrize("combo", COMBINATIONS, ids=["-".join(c) for c in COMBINATIONS])
def test_every_combination_fast_equals_exact_within_the_table_bound(combo: tuple[str, ...]) -> None:
    rb = variant(*combo)
    fast, exact = FastEngine(rb), ExactEngine(rb)
    rng = np.random.default_rng(7)
    x = {"e1": rng.uniform(-1.2, 1.2, 300), "e3": rng.uniform(-3.3, 3.3, 300)}
    a, b = fast.evaluate(x)["u"], exact.evaluate(x)["u"]
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = ~np.isnan(a)        # fresh points, none of those the bound was measured at
    assert np.max(np.abs(a[ok] - b[ok]), initial=0.0) <= fast.error_bounds["u"] + 1e-12


@pytest.mark.parametrize("implication", ["product"])
def test_what_skfuzzy_cannot_express_is_refused_naming_the_engines_that_can(implication: str) -> None:
    rb = variant("min", "max", implication, "max", "centroid")
    with pytest.raises(InputError, match="op.toml: inference.implication: scikit-fuzzy 0.5.0 has only min implication; "
                                         "the exact and fast engines"):
        SkfuzzyEngine(rb, "op.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)   # the test file is in the first form on purpose
        hedged = loads(OPERATORS.replace('if = { e1 = "not W" }', 'if = { e1 = "not very W" }'), "h.toml")
    with pytest.raises(InputError, match=r"h.toml: rules\[3\].if.e1: scikit-fuzzy has no hedges"):
        SkfuzzyEngine(hedged, "h.toml")
    sugeno = load(ROOT / "rulebases" / "examples" / "tipper_sugeno.toml")
    with pytest.raises(InputError, match="type: scikit-fuzzy has no Sugeno systems"):
        SkfuzzyEngine(sugeno, "s.toml")


def one_input(clause: str, and_: str = "min", or_: str = "max") -> RuleBase:
    text = f'''name = "h"
[inference]
and = "{and_}"
or = "{or_}"
resolution = 101
[inputs.a]
universe = [0.0, 1.0]
terms.good = {{ shape = "trimf", params = [0.0, 1.0, 1.0] }}
[inputs.b]
universe = [0.0, 1.0]
terms.high = {{ shape = "gaussmf", params = [1.0, 0.4] }}
[outputs.y]
universe = [0.0, 1.0]
terms.t = {{ shape = "trimf", params = [0.0, 0.5, 1.0] }}
[[rules]]
if = {clause}
then = {{ y = "t" }}
'''
    return loads(text, "h.toml")


@pytest.mark.parametrize("clause, formula", [
    ("not good", lambda m: 1 - m), ("very good", lambda m: m ** 2), ("extremely good", lambda m: m ** 3),
    ("somewhat good", np.sqrt), ("more_or_less good", np.sqrt), ("not very good", lambda m: 1 - m ** 2),
    ("very not good", lambda m: (1 - m) ** 2), ("very very good", lambda m: m ** 4),
    ("not somewhat good", lambda m: 1 - np.sqrt(m)),
])
def test_hedges_follow_their_formulas(clause: str, formula) -> None:
    rb = one_input(f'{{ a = "{clause}" }}')
    x = np.random.default_rng(2).uniform(-0.2, 1.2, 300)
    mu = np.clip(x, 0, 1)                       # trimf [0 1 1] on [0, 1] is the identity, clipped as inputs are
    got = rb.firing(a=x, b=np.zeros_like(x))["rule_1"]
    np.testing.assert_allclose(got, formula(mu), rtol=0, atol=1e-12)


@pytest.mark.parametrize("and_, or_, formula_and, formula_or", [
    ("min", "max", np.minimum, np.maximum),
    ("product", "probabilistic_sum", lambda p, q: p * q, lambda p, q: p + q - p * q),
    ("bounded_difference", "bounded_sum", lambda p, q: np.maximum(0, p + q - 1), lambda p, q: np.minimum(1, p + q)),
])
def test_and_or_operators_follow_their_formulas(and_: str, or_: str, formula_and, formula_or) -> None:
    rng = np.random.default_rng(3)
    a, b = rng.uniform(0, 1, 300), rng.uniform(0, 1, 300)
    mu_a = np.interp(a, np.linspace(0, 1, 101), np.linspace(0, 1, 101))
    mu_b = np.interp(b, np.linspace(0, 1, 101), np.exp(-((np.linspace(0, 1, 101) - 1) ** 2) / (2 * 0.4 ** 2)))
    for join, formula in (("and", formula_and), ("or", formula_or)):
        rb = one_input(f'{{ a = "good", b = "high" }}\njoin = "{join}"', and_, or_)
        np.testing.assert_allclose(rb.firing(a=a, b=b)["rule_1"], formula(mu_a, mu_b), rtol=0, atol=1e-12)


def test_arrays_give_what_plain_skfuzzy_gives_point_by_point() -> None:
    """Issue 12 item 8: the vectorised exact engine against an independent reference, not itself."""
    rb = load(ROOT / "rulebases" / "coupled.toml")
    rng = np.random.default_rng(5)
    pts = {"range_error": rng.uniform(-0.1, 1.1, 300), "heading_error": rng.uniform(-3.5, 3.5, 300)}
    many = rb.evaluate(pts)
    for k in range(300):
        lib = library_outputs(rb, {n: float(v[k]) for n, v in pts.items()})
        for o in rb.outputs:
            assert math.isclose(many[o][k], lib[o], rel_tol=0, abs_tol=1e-12), (o, k)


def test_no_rule_fired_is_nan_on_every_engine() -> None:
    rb = loads(OPERATORS.replace('signal = "e1"\n', "").replace('signal = "e3"\n', "").replace(
        'command = "omega"\n', "").replace('default = 0.0\n', "").replace('no_rule_fired = "hold"\n', ""), "ops.toml")
    holey = rb.model_copy(update={"rules": [rb.rules[0]]})
    x = {"e1": 0.9, "e3": 2.5}                           # e1 N and e3 N are both ~0 here: rule 1 cannot fire
    assert math.isnan(ExactEngine(holey).evaluate(x)["u"]) and math.isnan(FastEngine(holey).evaluate(x)["u"])
    assert math.isnan(SkfuzzyEngine(holey).evaluate(x)["u"])
    arr = ExactEngine(holey).evaluate({"e1": np.array([0.9, -0.9]), "e3": np.array([2.5, -2.5])})["u"]
    assert math.isnan(arr[0]) and math.isfinite(arr[1])
