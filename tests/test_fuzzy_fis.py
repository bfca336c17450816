"""MATLAB .fis interchange: round trips, imported systems evaluate like scikit-fuzzy built
directly, and broken .fis files give located messages."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.fuzzy.definition import check_file, load
from workbench.fuzzy.fast import FastEngine
from workbench.fuzzy.fis import dumps_fis, loads_fis

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "fuzzy"
SHIPPED = sorted((ROOT / "rulebases").glob("*.toml"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_toml_fis_toml_round_trip_keeps_what_fis_holds(path: Path) -> None:
    rb = load(path)
    back = loads_fis(dumps_fis(rb), "x.fis")
    assert back.rules == rb.rules
    assert (back.inference.and_, back.inference.or_, back.inference.implication, back.inference.aggregation,
            back.inference.defuzzification) == (rb.inference.and_, rb.inference.or_, rb.inference.implication,
                                                rb.inference.aggregation, rb.inference.defuzzification)
    for group, other in ((rb.inputs, back.inputs), (rb.outputs, back.outputs)):
        for name, var in group.items():
            assert other[name].universe == var.universe and other[name].terms == var.terms


def test_fis_round_trip_is_textually_stable() -> None:
    rb = load(DATA / "steer.fis")
    assert dumps_fis(loads_fis(dumps_fis(rb), "a.fis")) == dumps_fis(rb)


def test_matlab_parameter_order_is_converted() -> None:
    rb = load(DATA / "steer.fis")
    assert rb.inputs["e2"].terms["Z"].params == [0.0, 0.2]            # gaussmf [sigma c] -> [mean sigma]
    assert rb.inputs["e2"].terms["P"].params == [0.3, 8.0]            # sigmf [a c] -> [b c]
    assert rb.outputs["omega"].terms["Z"].params == [-0.5, 0.5, 0.5, 0.5]
    assert rb.rules[2].join == "or" and rb.rules[2].weight == 0.8 and rb.rules[3].if_["e2"] == "not Z"


def test_imported_fis_evaluates_like_skfuzzy_built_directly() -> None:
    import skfuzzy as fuzz
    import skfuzzy.control as ctrl

    rb = load(DATA / "steer.fis")
    res = rb.inference.resolution
    e2 = ctrl.Antecedent(np.linspace(-1, 1, res), "e2")
    e3 = ctrl.Antecedent(np.linspace(-3, 3, res), "e3")
    om = ctrl.Consequent(np.linspace(-5, 5, res), "omega")
    e2["N"] = fuzz.sigmf(e2.universe, -0.3, -8)
    e2["Z"] = fuzz.gaussmf(e2.universe, 0, 0.2)
    e2["P"] = fuzz.sigmf(e2.universe, 0.3, 8)
    e3["N"] = fuzz.trapmf(e3.universe, [-3, -3, -1, 0])
    e3["Z"] = fuzz.gbellmf(e3.universe, 0.8, 2, 0)
    e3["P"] = fuzz.trapmf(e3.universe, [0, 1, 3, 3])
    om["N"] = fuzz.trimf(om.universe, [-5, -5, 0])
    om["Z"] = fuzz.gauss2mf(om.universe, -0.5, 0.5, 0.5, 0.5)
    om["P"] = fuzz.trimf(om.universe, [0, 5, 5])
    rules = [ctrl.Rule(e2["N"] & e3["N"], om["N"]), ctrl.Rule(e2["Z"], om["Z"]),
             ctrl.Rule(e2["P"] | e3["P"], om["P"] % 0.8), ctrl.Rule(~e2["Z"] & e3["Z"], om["Z"] % 0.5)]
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))
    fast = FastEngine(rb, tables=False)
    rng = np.random.default_rng(0)
    for _ in range(200):
        x = {"e2": float(rng.uniform(-1, 1)), "e3": float(rng.uniform(-3, 3))}
        sim.input["e2"], sim.input["e3"] = x["e2"], x["e3"]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            sim.compute()
        assert math.isclose(fast.evaluate(x)["omega"], sim.output["omega"], rel_tol=0, abs_tol=1e-12)


@pytest.mark.parametrize("name, expected", [
    ("bad_sugeno.fis", "line 3: Type 'sugeno' is not supported; only Mamdani systems can be imported"),
    ("bad_truncated.fis", "[Output1]: missing section (file truncated?)"),
    ("bad_shape.fis", "line 27: unknown membership shape 'dsigmf'"),
    ("bad_rule_index.fis", "line 40: output 1 term index 4 is out of range 1..3"),
])
def test_broken_fis_gives_located_message(name: str, expected: str) -> None:
    with pytest.raises(InputError) as exc:
        check_file(DATA / name)
    msgs = [str(p) for p in exc.value.problems]
    assert any(m.startswith(str(DATA / name)) and expected in m for m in msgs), msgs


def test_fis_with_rule_count_mismatch_is_reported(tmp_path: Path) -> None:
    path = tmp_path / "short.fis"
    path.write_text((DATA / "steer.fis").read_text().replace("NumRules=4", "NumRules=5"))
    with pytest.raises(InputError, match=r"\[Rules\]: NumRules=5 but 4 rule lines \(file truncated\?\)"):
        check_file(path)
