"""The FuzzySystem methods and the engine registry against hand calculations and scikit-fuzzy.

The system: one input x on [0, 1] with triangles low (0, 0, 1) and high (0, 1, 1), one output y
on [0, 10] with small (0, 0, 10) and big (0, 10, 10); rule 1 low → small, rule 2 high → big.
At x the rules fire 1 − x and x (the triangles are linear). At x = 0 only "small" fires, clipped
at 1: the centroid of the triangle (0, 0, 10) is 10/3; at x = 1 that of (0, 10, 10) is 20/3;
at x = 0.5 both are clipped at 0.5 and the union is symmetric about 5.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.fuzzy import engines
from workbench.fuzzy.exact import ExactEngine
from workbench.fuzzy.io import loads
from workbench.fuzzy.system import FuzzySystem

TINY = '''
name = "tiny"
[inputs.x]
universe = [0.0, 1.0]
terms.low = { shape = "trimf", params = [0.0, 0.0, 1.0] }
terms.high = { shape = "trimf", params = [0.0, 1.0, 1.0] }
[outputs.y]
universe = [0.0, 10.0]
terms.small = { shape = "trimf", params = [0.0, 0.0, 10.0] }
terms.big = { shape = "trimf", params = [0.0, 10.0, 10.0] }
[[rules]]
if = { x = "low" }
then = { y = "small" }
[[rules]]
label = "up"
if = { x = "high" }
then = { y = "big" }
'''

TWO = '''
name = "two"
[inputs."x-in"]
universe = [0.0, 1.0]
terms.low = { shape = "trimf", params = [0.0, 0.0, 1.0] }
terms.high = { shape = "trimf", params = [0.0, 1.0, 1.0] }
[inputs.z]
universe = [0.0, 1.0]
terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }
[outputs.y]
universe = [0.0, 10.0]
terms.small = { shape = "trimf", params = [0.0, 0.0, 10.0] }
[[rules]]
if = { "x-in" = "low", z = "any" }
then = { y = "small" }
'''


@pytest.fixture(scope="module")
def tiny() -> FuzzySystem:
    return loads(TINY)


def test_evaluate_gives_the_hand_worked_centroids(tiny):
    # the exact engine integrates on scikit-fuzzy's sampled universe: 3 significant digits agree
    assert tiny.evaluate(x=0.5)["y"] == pytest.approx(5.0, abs=1e-9)
    out = tiny.evaluate(x=np.array([0.0, 1.0]))["y"]
    assert out == pytest.approx([10 / 3, 20 / 3], abs=2e-3)
    assert isinstance(tiny.evaluate(x=0.25)["y"], float)


def test_evaluate_takes_a_mapping_keywords_override_it(tiny):
    assert tiny.evaluate({"x": 0.0})["y"] == tiny.evaluate(x=0.0)["y"]
    assert tiny.evaluate({"x": 0.0}, x=0.5)["y"] == pytest.approx(5.0, abs=1e-9)
    two = loads(TWO)                                   # a name that is not an identifier
    assert two.evaluate({"x-in": 0.0, "z": 0.5})["y"] == pytest.approx(10 / 3, abs=2e-3)


def test_firing_and_explain_give_each_rules_activation_by_label(tiny):
    assert tiny.firing(x=0.25) == pytest.approx({"rule_1": 0.75, "up": 0.25})
    crisp, acts = tiny.explain(x=0.25)["y"]
    assert acts == pytest.approx({"rule_1": 0.75, "up": 0.25})
    assert crisp == pytest.approx(tiny.evaluate(x=0.25)["y"])
    assert tiny.firing({"x": 1.0}) == pytest.approx({"rule_1": 0.0, "up": 1.0})


def test_unknown_and_missing_inputs_are_all_reported_at_once(tiny):
    with pytest.raises(InputError) as info:
        tiny.evaluate(xx=0.5, w=1.0)
    assert [str(p) for p in info.value.problems] == [
        "evaluate: xx: unknown input 'xx' (did you mean 'x'?); inputs: x",
        "evaluate: w: unknown input 'w'; inputs: x",
        "evaluate: missing input(s): x",
    ]
    with pytest.raises(InputError) as info:
        tiny.firing()
    assert [str(p) for p in info.value.problems] == ["evaluate: missing input(s): x"]
    with pytest.raises(InputError):
        tiny.explain({"x": 0.1}, q=2)


def test_engines_by_name(tiny):
    assert isinstance(tiny.engine(), ExactEngine) and tiny.engine("exact").name == "exact"
    fast = tiny.engine("fast")
    assert fast.name == "fast"
    assert fast.evaluate({"x": np.array([0.5])})["y"] == pytest.approx([5.0], abs=1e-6)
    assert tiny.engine("skfuzzy").name == "skfuzzy"
    with pytest.raises(InputError) as info:
        tiny.engine("fastest")
    assert str(info.value.problems[0]) == "engine: unknown engine 'fastest' (did you mean 'fast'?); valid: exact, fast, skfuzzy"
    with pytest.raises(InputError) as info:
        engines.make_engine(tiny, "nope")
    assert str(info.value.problems[0]).startswith("argument --engine: unknown engine 'nope'")
    assert engines.make_engine(tiny).name == "fast"      # the default engine


def test_to_skfuzzy_is_a_control_system_scikit_fuzzy_evaluates_the_same(tiny):
    import skfuzzy.control as ctrl

    system = tiny.to_skfuzzy()
    assert isinstance(system, ctrl.ControlSystem)
    sim = ctrl.ControlSystemSimulation(system)
    for x in (0.0, 0.3, 0.8):
        sim.input["x"] = x
        sim.compute()
        assert sim.output["y"] == pytest.approx(tiny.evaluate(x=x)["y"], rel=1e-9)


def test_from_skfuzzy_gives_back_an_equal_system(tiny):
    back = FuzzySystem.from_skfuzzy(tiny.to_skfuzzy(), name="tiny")
    assert isinstance(back, FuzzySystem) and back.name == "tiny"
    for x in (0.0, 0.3, 0.8):
        assert back.evaluate(x=x)["y"] == pytest.approx(tiny.evaluate(x=x)["y"], rel=1e-12)
    assert FuzzySystem.from_skfuzzy(tiny.to_skfuzzy()).name == "from_skfuzzy"


def test_fast_engines_are_shared_by_content_and_at_most_64_kept(tiny, monkeypatch, tmp_path):
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(engines, "_FAST", {f"k{i}": object() for i in range(63)})
    first = engines.make_engine(tiny, "fast")
    assert len(engines._FAST) == 64 and "k0" in engines._FAST            # 63 + 1: nothing evicted yet
    assert engines.make_engine(loads(TINY), "fast") is first            # same content: the same engine
    other = loads(TINY.replace('name = "tiny"', 'name = "other"').replace("10.0, 10.0]", "10.0, 10.5]"))
    engines.make_engine(other, "fast")
    assert len(engines._FAST) == 64 and "k0" not in engines._FAST and "k1" in engines._FAST   # the oldest goes


def test_a_fast_engine_reuses_kept_tables_without_building(tiny, monkeypatch, tmp_path):
    from workbench.fuzzy import fast

    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(engines, "_FAST", {})
    built = engines.make_engine(tiny, "fast")
    monkeypatch.setattr(engines, "_FAST", {})

    def refuse(*a, **k):
        raise AssertionError("the kept tables were not reused")

    monkeypatch.setattr(fast, "build_table", refuse)
    again = engines.make_engine(tiny, "fast")
    assert again is not built and again.tables[0].values == built.tables[0].values


def test_input_errors_list_every_name_of_a_two_input_system():
    two = loads(TWO)
    with pytest.raises(InputError) as info:
        two.evaluate(q=1.0)
    assert [str(p) for p in info.value.problems] == ["evaluate: q: unknown input 'q'; inputs: x-in, z",
                                                     "evaluate: missing input(s): x-in, z"]


def test_what_scikit_fuzzy_cannot_express_is_located_in_the_systems_name():
    sugeno = loads('''
name = "my sugeno"
type = "sugeno"
[inputs.x]
universe = [0.0, 1.0]
terms.low = { shape = "trimf", params = [0.0, 0.0, 1.0] }
[outputs.y]
universe = [0.0, 10.0]
terms.c = { shape = "constant", params = [2.0] }
[[rules]]
if = { x = "low" }
then = { y = "c" }
''')
    with pytest.raises(InputError) as info:
        sugeno.to_skfuzzy()
    assert info.value.problems and all(p.source == "my sugeno" for p in info.value.problems)
    for where, make in (("argument --engine", lambda: engines.make_engine(sugeno, "skfuzzy")),
                        ("engine", lambda: sugeno.engine("skfuzzy"))):
        with pytest.raises(InputError) as info:
            make()
        assert info.value.problems and all(p.source == where for p in info.value.problems)


def test_a_control_system_no_rule_file_can_hold_is_refused_located_in_it():
    """Two scikit-fuzzy rules with the same antecedent and different consequents: the library takes
    them, a rule file refuses the contradiction."""
    import numpy as np
    import skfuzzy as fuzz
    import skfuzzy.control as ctrl

    x = ctrl.Antecedent(np.linspace(0, 1, 11), "x")
    y = ctrl.Consequent(np.linspace(0, 10, 11), "y")
    x["low"] = fuzz.trimf(x.universe, [0, 0, 1])
    y["small"] = fuzz.trimf(y.universe, [0, 0, 10])
    y["big"] = fuzz.trimf(y.universe, [0, 10, 10])
    system = ctrl.ControlSystem([ctrl.Rule(x["low"], y["small"]), ctrl.Rule(x["low"], y["big"])])
    with pytest.raises(InputError) as info:
        FuzzySystem.from_skfuzzy(system)
    assert [(p.source, p.location) for p in info.value.problems] == [("ControlSystem", "rules[1]")]
    assert "contradicts rules[0]" in info.value.problems[0].message
