"""workbench tune: the search space keeps membership order by construction, bad specs are located
errors with exit 2, a study resumes, the tuned file keeps the original's comments and validates,
and tuning recovers most of what a detuned rule base lost."""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from workbench.cli import cli
from workbench.errors import InputError
from workbench.files import parse_toml
from workbench.fuzzy.io import loads
from workbench.fuzzy.membership import param_problem
from workbench.tune.space import make_space
from workbench.tune.spec import read_spec
from workbench.tune.run import tune
from tests.conftest import write_scenario

ROOT = Path(__file__).resolve().parents[1]


def _scenario(tmp: Path, duration: float = 6.0) -> Path:
    text = (ROOT / "scenarios" / "paper.toml").read_text(encoding="utf-8")
    text = re.sub(r"duration = [0-9.]+", f"duration = {duration}", text)
    path = tmp / "short.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _spec(tmp: Path, body: str, name: str = "spec.toml") -> Path:
    return write_scenario(tmp, body, name)   # any text file: a spec here


FUZZY = """
name = "t"
controller = "fuzzy"
seed = 3
[options]
rulebase = "{rulebase}"
engine = "fast"
[training]
scenarios = ["{scenario}"]
starts = 2
base_start = true
[budget]
evaluations = {n}
[optimiser]
sampler = "cmaes"
batch = 6
"""


def _fuzzy_spec(tmp: Path, membership: str, n: int = 4, rulebase: Path | None = None, name: str = "spec.toml") -> Path:
    scenario = _scenario(tmp)
    rb = rulebase or ROOT / "rulebases" / "paper.toml"
    return _spec(tmp, FUZZY.format(rulebase=rb.as_posix(), scenario=scenario.as_posix(), n=n) + membership, name)


def test_every_point_of_the_unit_cube_decodes_to_ordered_shapes_and_terms(tmp_path):
    """Random and corner points (u in {0, 1}) of the space over both inputs and both outputs give
    parameters that scikit-fuzzy's conventions accept (param_problem), inside their bounds, with
    the terms' centres in file order."""
    spec = _fuzzy_spec(tmp_path, "".join(f'[[membership]]\nvariable = "{v}"\nspread = 0.3\n' for v in
                                          ("inputs.range_error", "inputs.heading_error", "outputs.v", "outputs.omega")))
    loaded = read_spec(spec)
    data = parse_toml((ROOT / "rulebases" / "paper.toml").read_text(encoding="utf-8"), "rb")
    space = make_space(loaded.spec, data, str(spec))
    names = [d.name for d in space.dimensions]
    assert len(names) == (6 * 3 + 4) + (5 * 3 + 2 * 4) + 7 * 3 + 7 * 3   # trimf 3, trapmf 4 parameters
    rng = np.random.default_rng(0)
    points = [dict(zip(names, rng.uniform(size=len(names)))) for _ in range(300)]
    points += [dict(zip(names, rng.integers(0, 2, size=len(names)).astype(float))) for _ in range(100)]
    for point in points:
        _, edits = space.decode(point)
        values = {tuple(p[:2]) + (p[3], p[5]): v for p, v in edits}
        for vs in space.variables:
            terms = data[vs.group][vs.variable]["terms"]
            centres = []
            for t, term in terms.items():
                params = [values[(vs.group, vs.variable, t, i)] for i in range(len(term["params"]))]
                assert param_problem(term["shape"], params) == "", (t, params)
                centres.append(params[1])
                for n in vs.nodes:
                    if n.term == t:
                        assert n.low - 1e-12 <= params[n.index] <= n.high + 1e-12
            assert centres == sorted(centres)


def test_the_original_point_decodes_to_the_original_rule_base(tmp_path):
    spec = _fuzzy_spec(tmp_path, '[[membership]]\nvariable = "outputs.omega"\nspread = 0.1\n')
    data = parse_toml((ROOT / "rulebases" / "paper.toml").read_text(encoding="utf-8"), "rb")
    space = make_space(read_spec(spec).spec, data, str(spec))
    _, edits = space.decode(space.original())
    for path, value in edits:
        assert value == pytest.approx(data[path[0]][path[1]]["terms"][path[3]]["params"][path[5]], abs=1e-12)


@pytest.mark.parametrize("extra, where, says", [
    ('[[membership]]\nvariable = "inputs.heading_error"\nterms = ["ZZ"]\n', "membership[0].terms[0]", "has no term 'ZZ'"),
    ('[[membership]]\nvariable = "inputs.nope"\n', "membership[0].variable", "nope"),
    ('[[membership]]\nvariable = "outputs.omega"\nterms = ["Z"]\nbounds = { Z = [[-3, -3], [2, 4], [0, 1]] }\n',
     "membership[0].bounds.Z[1]", "bounds break the order"),
    ('[[gains]]\noption = "q[1]"\nlow = 1\nhigh = 2\n', "gains[0].option", "set the whole option"),
])
def test_a_spec_the_rule_base_refuses_is_a_located_error(tmp_path, extra, where, says):
    spec = _fuzzy_spec(tmp_path, extra)
    with pytest.raises(InputError) as exc:
        tune(spec, tmp_path / "out", workers=1)
    text = str(exc.value)
    assert f"{spec}: {where}:" in text and says in text
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("body, where", [
    ("[budget]\nevaluations = 0\n", "budget.evaluations"),
    ("[objective]\nmetrics = { total_eror = 1.0 }\n", "objective.metrics.total_eror"),
    ("[objective]\naggregate = \"median\"\n", "objective.aggregate"),
    ("[[gains]]\noption = \"kx\"\nlow = 5\nhigh = 1\n", "gains[0]"),
    ("[[gains]]\noption = \"kx\"\nlow = 0\nhigh = 1\nlog = true\n", "gains[0].low"),
])
def test_bad_spec_values_exit_2_with_the_key(tmp_path, body, where):
    scenario = _scenario(tmp_path)
    base = f'controller = "kanayama"\n[training]\nscenarios = ["{scenario.as_posix()}"]\n'
    if "[[gains]]" not in body:
        base += '[[gains]]\noption = "ky"\nlow = 1\nhigh = 100\n'
    spec = _spec(tmp_path, base + body)
    result = CliRunner().invoke(cli, ["tune", str(spec), "--out", str(tmp_path / "o"), "--workers", "1"])
    assert result.exit_code == 2, result.output
    assert f"{spec}: {where}:" in result.output and "Traceback" not in result.output


KANAYAMA = """
name = "{name}"
controller = "kanayama"
seed = 5
[options]
kx = 0.3
ky = 3.0
ktheta = 1.0
[training]
scenarios = ["{scenario}"]
starts = 3
[budget]
evaluations = {n}
[optimiser]
sampler = "{sampler}"
batch = 4
[[gains]]
option = "kx"
low = 0.1
high = 20.0
log = true
[[gains]]
option = "ky"
low = 1.0
high = 300.0
log = true
"""


def test_resume_continues_the_same_study(tmp_path):
    """A second call with a larger budget keeps the first call's trials (same parameters, same
    values) and adds trials up to the new budget; the same budget again runs nothing."""
    spec = _spec(tmp_path, KANAYAMA.format(name="k", scenario=_scenario(tmp_path).as_posix(), n=8, sampler="cmaes"))
    first, _ = tune(spec, tmp_path / "o", workers=1, write=False)
    before = [(t.params, t.value) for t in first.study.trials]
    second, _ = tune(spec, tmp_path / "o", workers=1, evaluations=12, write=False)
    after = [(t.params, t.value) for t in second.study.trials]
    assert len(before) == 8 and len(after) == 12 and after[:8] == before
    third, _ = tune(spec, tmp_path / "o", workers=1, evaluations=12, write=False)
    assert third.trials_run == 0 and len(third.study.trials) == 12


def test_a_storage_of_another_study_is_refused(tmp_path):
    scenario = _scenario(tmp_path).as_posix()
    a = _spec(tmp_path, KANAYAMA.format(name="a", scenario=scenario, n=4, sampler="tpe"), "a.toml")
    tune(a, tmp_path / "o", workers=1, write=False)
    b = _spec(tmp_path, KANAYAMA.format(name="b", scenario=scenario, n=4, sampler="tpe"), "b.toml")
    result = CliRunner().invoke(cli, ["tune", str(b), "--out", str(tmp_path / "o"), "--workers", "1"])
    assert result.exit_code == 2 and "belongs to another study (a)" in result.output
    changed = _spec(tmp_path, KANAYAMA.format(name="a", scenario=scenario, n=4, sampler="cmaes"), "a2.toml")
    result = CliRunner().invoke(cli, ["tune", str(changed), "--out", str(tmp_path / "o"), "--workers", "1"])
    assert result.exit_code == 2 and "made from a different spec" in result.output
    (tmp_path / "junk.db").write_text("not sqlite", encoding="utf-8")
    result = CliRunner().invoke(cli, ["tune", str(a), "--storage", str(tmp_path / "junk.db"), "--workers", "1"])
    assert result.exit_code == 2 and "junk.db: not an SQLite file" in result.output


V_TERMS = ("S", "M", "F", "VF", "VVF")


def _v_variant(text: str, factor: float) -> tuple[str, dict[str, list[float]]]:
    """The rule base with the speed terms S … VVF scaled by ``factor`` (each line marked), and the
    original parameters of those terms."""
    lines = text.splitlines(keepends=True)
    original: dict[str, list[float]] = {}
    in_v = False
    for i, line in enumerate(lines):
        in_v = line.startswith("[outputs.v]") or (in_v and not line.startswith("["))
        m = re.match(r'terms\.(\w+) = \{ shape = "trimf", params = \[(.*)\] \}', line)
        if in_v and m and m.group(1) in V_TERMS:
            params = [float(x) for x in m.group(2).split(",")]
            original[m.group(1)] = params
            lines[i] = f'terms.{m.group(1)} = {{ shape = "trimf", params = {[p * factor for p in params]} }}  # detuned\n'
    return "".join(lines), original


def test_tuning_a_detuned_rule_base_recovers_most_of_the_loss_and_keeps_its_comments(tmp_path):
    """The paper rule base's speed terms S … VVF scaled by 0.5 (a robot too slow to catch the
    reference) about double the tracking error on a 6 s run from two random starts. 24 CMA-ES
    trials over those five terms, each parameter within [0.3, 1.0] × its designed value (so the
    designed shapes sit in a corner of the box, not at its centre), win back at least 60 % of
    the loss. The written rule base holds every comment of the detuned original, validates, and
    every trial's shapes and term centres are in order."""
    text = (ROOT / "rulebases" / "paper.toml").read_text(encoding="utf-8").replace("lookup_refinement = 32",
                                                                                   "lookup_refinement = 4")
    detuned, original = _v_variant(text, 0.5)
    (tmp_path / "designed.toml").write_text(text, encoding="utf-8")
    rb = tmp_path / "detuned.toml"
    rb.write_text(detuned, encoding="utf-8")
    bounds = ", ".join(f"{t} = {[[round(0.3 * p, 6), round(p, 6)] for p in original[t]]}" for t in V_TERMS)
    membership = f'[[membership]]\nvariable = "outputs.v"\nterms = {list(V_TERMS)}\nbounds = {{ {bounds} }}\n'.replace("'", '"')
    spec = _fuzzy_spec(tmp_path, membership, n=24, rulebase=rb)
    reference = _fuzzy_spec(tmp_path, membership, n=1, rulebase=tmp_path / "designed.toml", name="designed.spec.toml")
    good, _ = tune(reference, tmp_path / "good", workers=1, write=False)
    outcome, written = tune(spec, tmp_path / "out", workers=1)
    lost = outcome.baseline - good.baseline
    assert lost > 0.5 * good.baseline, (good.baseline, outcome.baseline)   # the detuning hurts
    assert outcome.baseline - outcome.best >= 0.6 * lost, (good.baseline, outcome.baseline, outcome.best)
    tuned = tmp_path / "out" / "detuned.tuned.toml"
    assert tuned in written
    out_text = tuned.read_text(encoding="utf-8")
    for line in detuned.splitlines():
        if "#" in line:
            assert line.split("#", 1)[1] in out_text, line
    assert f"Training objective: untuned {outcome.baseline:.6g}, tuned {outcome.best:.6g}." in out_text
    v = loads(out_text).outputs["v"].terms
    assert [t.params[1] for t in v.values()] == sorted(t.params[1] for t in v.values())
    for trial in outcome.study.trials:
        _, edits = outcome.setup.space.decode(trial.params)
        values: dict[str, list[float]] = {}
        for path, value in edits:
            values.setdefault(str(path[3]), []).append(value)
        assert all(param_problem("trimf", p) == "" for p in values.values())
        assert [values[t][1] for t in V_TERMS] == sorted(values[t][1] for t in V_TERMS)
        for t in V_TERMS:
            assert all(0.3 * o - 1e-9 <= x <= o + 1e-9 for x, o in zip(values[t], original[t]))
    assert (tmp_path / "out" / "convergence.png").stat().st_size > 1000


def test_the_shipped_specs_check(tmp_path):
    """workbench check knows tuning specs: the shipped ones pass, a bad one is located (exit 2)."""
    result = CliRunner().invoke(cli, ["check", *[str(p) for p in sorted((ROOT / "tuning").glob("*.toml"))]])
    assert result.exit_code == 0, result.output
    spec = _fuzzy_spec(tmp_path, '[[membership]]\nvariable = "inputs.heading_error"\nterms = ["Q"]\n')
    result = CliRunner().invoke(cli, ["check", str(spec)])
    assert result.exit_code == 2 and "membership[0].terms[0]: variable inputs.heading_error has no term 'Q'" in result.output


@pytest.mark.parametrize("args, says", [
    (["--evaluations", "0"], "argument --evaluations: must be >= 1, got 0"),
    (["--seconds", "-1"], "argument --seconds: must be a number >= 0"),
    (["--workers", "0"], "argument --workers: must be >= 1"),
])
def test_bad_arguments_exit_2_before_anything_runs(tmp_path, args, says):
    spec = _spec(tmp_path, KANAYAMA.format(name="k", scenario=_scenario(tmp_path).as_posix(), n=4, sampler="tpe"))
    result = CliRunner().invoke(cli, ["tune", str(spec), "--out", str(tmp_path / "o"), *args])
    assert result.exit_code == 2 and says in result.output, result.output
    assert not (tmp_path / "o").exists()


def test_a_storage_folder_is_refused(tmp_path):
    spec = _spec(tmp_path, KANAYAMA.format(name="k", scenario=_scenario(tmp_path).as_posix(), n=4, sampler="tpe"))
    (tmp_path / "d").mkdir()
    result = CliRunner().invoke(cli, ["tune", str(spec), "--storage", str(tmp_path / "d"), "--workers", "1"])
    assert result.exit_code == 2 and "is a folder" in result.output


def test_tuned_mpc_settings_keep_the_settings_file_and_validate(tmp_path):
    """An MPC study tuning one weight (Q[1]) writes settings/mpc.toml back with every comment and
    the tuned weight in place; the file passes workbench check."""
    scenario = _scenario(tmp_path, duration=3.0).as_posix()
    spec = _spec(tmp_path, f'''
name = "m"
controller = "mpc"
seed = 2
[options]
settings = "{(ROOT / "settings" / "mpc.toml").as_posix()}"
q = [1.0, 40.0, 0.1]
[training]
scenarios = ["{scenario}"]
[budget]
evaluations = 4
[optimiser]
sampler = "tpe"
[[gains]]
option = "q[1]"
low = 1.0
high = 200.0
log = true
''')
    outcome, written = tune(spec, tmp_path / "o", workers=1)
    tuned = tmp_path / "o" / "mpc.tuned.toml"
    assert tuned in written
    text = tuned.read_text(encoding="utf-8")
    for line in (ROOT / "settings" / "mpc.toml").read_text(encoding="utf-8").splitlines():
        if "#" in line:
            assert line.split("#", 1)[1] in text
    data = parse_toml(text, "tuned")
    assert data["mpc"]["q"][1] == pytest.approx(outcome.best_point["q[1]"])
    assert data["mpc"]["q"][0] == 1.0 and data["mpc"]["horizon"] == 4
    assert CliRunner().invoke(cli, ["check", str(tuned)]).exit_code == 0


def test_a_wall_time_budget_stops_asking_for_trials(tmp_path):
    """With --seconds already spent after the untuned evaluation no trial is asked for; the
    study is still written and a later call without the limit continues it."""
    spec = _spec(tmp_path, KANAYAMA.format(name="k", scenario=_scenario(tmp_path).as_posix(), n=4, sampler="tpe"))
    outcome, _ = tune(spec, tmp_path / "o", workers=1, seconds=1e-9, write=False)
    assert outcome.trials_run == 0 and [t.state.name for t in outcome.study.trials] == ["WAITING"]   # the untuned point, queued
    assert math.isnan(outcome.best) and outcome.best_point is None
    again, _ = tune(spec, tmp_path / "o", workers=1, write=False)
    assert again.trials_run == 4 and again.study.trials[0].params == {"kx": 0.3, "ky": 3.0}


def test_rule_weights_decode_into_a_valid_rule_base_and_bad_indices_are_located(tmp_path):
    from workbench.sweep.files import rulebase_variant

    text = (ROOT / "rulebases" / "paper.toml").read_text(encoding="utf-8")
    data = parse_toml(text, "rb")
    spec = _fuzzy_spec(tmp_path, "[[weights]]\nrules = [0, 13]\nlow = 0.25\nhigh = 0.75\n")
    space = make_space(read_spec(spec).spec, data, str(spec))
    assert [d.name for d in space.dimensions] == ["rules[0].weight", "rules[13].weight"]
    assert space.original() is None            # the file's weights (1.0) lie outside [0.25, 0.75]
    _, edits = space.decode({"rules[0].weight": 0.3, "rules[13].weight": 0.7})
    assert edits == [(["rules", 0, "weight"], 0.3), (["rules", 13, "weight"], 0.7)]
    rb = loads(rulebase_variant(text, edits, "t")[0])
    assert [r.weight for r in rb.rules] == [0.3] + [1.0] * 12 + [0.7]
    bad = _fuzzy_spec(tmp_path, "[[weights]]\nrules = [14]\n", name="bad.toml")
    with pytest.raises(InputError) as exc:
        make_space(read_spec(bad).spec, data, str(bad))
    assert f"{bad}: weights[0].rules[0]: no rule 14: the rule base has 14 rules (0 … 13)" in str(exc.value)
