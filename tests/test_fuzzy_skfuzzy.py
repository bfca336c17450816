"""scikit-fuzzy interchange: to_skfuzzy gives ONE ControlSystem whose plain simulation computes
every output as the exact engine does; from_skfuzzy reads the tutorial's own ControlSystem back
into a rule base that gives the tutorial's number; every shape is recognised from its samples."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.fuzzy.io import dumps, load, loads
from workbench.fuzzy.membership import SHAPES, library_sample, sample
from workbench.fuzzy.skfuzzy_import import recognise
from workbench.fuzzy.system import FuzzySystem

ROOT = Path(__file__).resolve().parents[1]
MAMDANI = [p for p in sorted((ROOT / "rulebases").rglob("*.toml")) if "sugeno" not in p.name]


def simulate(system, values: dict[str, float]) -> dict[str, float]:
    import skfuzzy.control as ctrl

    sim = ctrl.ControlSystemSimulation(system)
    for name, v in values.items():
        sim.input[name] = v
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        sim.compute()
    return dict(sim.output)


@pytest.mark.parametrize("path", MAMDANI, ids=[p.name for p in MAMDANI])
def test_one_control_system_computes_every_output_like_the_exact_engine(path: Path) -> None:
    import skfuzzy.control as ctrl

    rb = load(path)
    system = rb.to_skfuzzy()
    assert isinstance(system, ctrl.ControlSystem)
    assert {c.label for c in system.consequents} == set(rb.outputs)
    rng = np.random.default_rng(4)
    for _ in range(40):
        x = {n: float(rng.uniform(*v.universe)) for n, v in rb.inputs.items()}
        lib, ours = simulate(system, x), rb.evaluate(x)
        for o in rb.outputs:
            if o in lib:
                assert math.isclose(lib[o], ours[o], rel_tol=0, abs_tol=1e-12), (o, x)
            else:
                assert math.isnan(ours[o])   # the library's lenient drop: no rule of o fired


def tutorial_control_system():
    """scikit-fuzzy's tipping tutorial, as its documentation writes it."""
    import skfuzzy as fuzz
    import skfuzzy.control as ctrl

    quality = ctrl.Antecedent(np.arange(0, 11, 1), "quality")
    service = ctrl.Antecedent(np.arange(0, 11, 1), "service")
    tip = ctrl.Consequent(np.arange(0, 26, 1), "tip")
    quality.automf(3)
    service.automf(3)
    tip["low"] = fuzz.trimf(tip.universe, [0, 0, 13])
    tip["medium"] = fuzz.trimf(tip.universe, [0, 13, 25])
    tip["high"] = fuzz.trimf(tip.universe, [13, 25, 25])
    rules = [ctrl.Rule(quality["poor"] | service["poor"], tip["low"]),
             ctrl.Rule(service["average"], tip["medium"]),
             ctrl.Rule(service["good"] | quality["good"], tip["high"])]
    return ctrl.ControlSystem(rules)


def test_tutorial_number_from_the_shipped_file_and_from_its_own_control_system() -> None:
    shipped = load(ROOT / "rulebases" / "examples" / "tipping.toml")
    assert shipped.evaluate(quality=6.5, service=9.8)["tip"] == 19.847607361963192
    assert simulate(tutorial_control_system(), {"quality": 6.5, "service": 9.8})["tip"] == 19.847607361963192
    back = FuzzySystem.from_skfuzzy(tutorial_control_system(), "tipping")
    assert back.evaluate(quality=6.5, service=9.8)["tip"] == 19.847607361963192
    again = loads(dumps(back), "tipping.toml")
    assert again == back and simulate(again.to_skfuzzy(), {"quality": 6.5, "service": 9.8})["tip"] == 19.847607361963192


SHAPE_PARAMS = {"trimf": [1.0, 4.0, 7.5], "trapmf": [-2.0, 1.0, 3.0, 8.0], "gaussmf": [3.3, 1.7], "gbellmf": [2.0, 3.0, 4.5],
                "sigmf": [5.0, -1.5], "smf": [1.0, 6.0], "zmf": [2.0, 7.0], "pimf": [0.0, 2.0, 5.0, 9.0],
                "gauss2mf": [3.0, 1.0, 6.0, 2.0], "psigmf": [2.0, 3.0, 7.0, -3.0], "dsigmf": [2.0, 3.0, 7.0, 3.0]}


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_every_shape_is_recognised_from_its_samples(shape: str) -> None:
    x = np.linspace(-1.0, 10.0, 111)
    mf = library_sample(shape, SHAPE_PARAMS[shape], x)
    found = recognise(x, mf)
    assert found is not None
    assert np.max(np.abs(sample(found[0], found[1], x) - mf)) <= 1e-9


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_our_shape_formulas_equal_the_librarys(shape: str) -> None:
    x = np.linspace(-3.0, 12.0, 2001)
    np.testing.assert_array_equal(sample(shape, SHAPE_PARAMS[shape], x), library_sample(shape, SHAPE_PARAMS[shape], x))


def test_what_a_rule_file_cannot_hold_is_refused_with_its_place() -> None:
    import skfuzzy as fuzz
    import skfuzzy.control as ctrl

    a = ctrl.Antecedent(np.array([0.0, 0.1, 0.5, 1.0]), "a")        # uneven universe
    b = ctrl.Antecedent(np.linspace(0, 1, 11), "b")
    y = ctrl.Consequent(np.linspace(0, 1, 11), "y")
    a["lo"] = fuzz.trimf(a.universe, [0, 0, 1])
    b["lo"] = np.array([0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0.0])          # no shape
    b["hi"] = fuzz.trimf(b.universe, [0, 1, 1])
    y["z"] = fuzz.trimf(y.universe, [0, 0.5, 1])
    system = ctrl.ControlSystem([ctrl.Rule((a["lo"] & b["hi"]) | b["lo"], y["z"])])
    with pytest.raises(InputError) as exc:
        FuzzySystem.from_skfuzzy(system)
    msgs = [str(p) for p in exc.value.problems]
    assert any("a.universe: needs at least 3 evenly spaced points" in m for m in msgs), msgs
    assert any("b['lo']: its membership samples match none of the shapes" in m for m in msgs), msgs
    assert any("mixes AND and OR" in m for m in msgs), msgs


def test_the_documented_python_example_runs_as_written(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    text = (ROOT / "docs" / "rulebases.md").read_text()
    block = text.split("## From Python, and scikit-fuzzy")[1].split("```python\n")[1].split("```")[0]
    script = tmp_path / "example.py"
    script.write_text(block)
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    res = subprocess.run([sys.executable, str(script)], cwd=ROOT, capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("19.847607361963192") == 3, res.stdout
