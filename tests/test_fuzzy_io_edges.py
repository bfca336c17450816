"""``workbench.fuzzy.io`` at the edges its other tests leave open: ``migrate`` word for word on a
hand-written old-form file (the comment it adds, a BOM, notes that hold a ``[binding]`` line, every
problem of a file reported together, the extension refusal), the old-form note's text and where
it points, what ``dumps`` always writes, and ``rewrite`` on files whose tables hold only defaults,
gain a rule, gain an aliased key, or carry an opaque ``[binding]`` of any shape.

Independent truth: the expected texts are written out by hand below from the documented moves of
:mod:`workbench.fuzzy.legacy` (``inputs.X.signal`` → ``binding.inputs.X``, ``outputs.Y.command`` →
``binding.outputs.Y``); Python's own ``tomllib`` decides what is valid TOML; a rewritten file is
read back with ``loads`` and compared with the rule base it was asked to hold."""

from __future__ import annotations

import sys
import tomllib
import warnings

import pytest

from tests.conftest import ROOT
from workbench.errors import InputError
from workbench.fuzzy.io import dumps, load, loads, migrate, migrate_text, rewrite
from workbench.fuzzy.legacy import LegacyFormWarning

OLD = '''# a tiny old-form system
name = "tiny"
notes = """
first line
[binding]
last line"""

[inputs.e]
signal = "e1"
universe = [-1.0, 1.0]
terms.neg = { shape = "trimf", params = [-1.0, -1.0, 1.0] }
terms.pos = { shape = "trimf", params = [-1.0, 1.0, 1.0] }

[outputs.u]
command = "omega"
universe = [-2.0, 2.0]
terms.low = { shape = "trimf", params = [-2.0, -2.0, 2.0] }
terms.high = { shape = "trimf", params = [-2.0, 2.0, 2.0] }

[[rules]]
if = { e = "neg" }
then = { u = "low" }

[[rules]]
if = { e = "pos" }
then = { u = "high" }
'''

# OLD with its two binding keys taken out of the variables and put into a [binding] table at the
# end, under migrate's two-line comment (docs/rulebases.md); the notes keep their "[binding]" line.
NEW = OLD.replace('signal = "e1"\n', "").replace('command = "omega"\n', "") + '''
# How the robot's tracking controller reads and drives this system (workbench migrate moved
# it here from the variables; see docs/rulebases.md).
[binding]
inputs = {e = "e1"}

[binding.outputs]
u = {command = "omega"}
'''

NOTES = "first line\n[binding]\nlast line"     # TOML drops the newline right after the opening """
TIPPER = (ROOT / "rulebases" / "examples" / "tipper.toml").read_text(encoding="utf-8")


def quiet_loads(text: str, source: str = "rulebase"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LegacyFormWarning)
        return loads(text, source)


def test_migrate_text_moves_the_binding_under_its_comment_word_for_word():
    assert migrate_text(OLD, "old.toml") == (NEW, True)
    assert loads(NEW).notes == NOTES == quiet_loads(OLD).notes     # the notes' own "[binding]" line untouched
    assert loads(NEW) == quiet_loads(OLD)


def test_migrate_reads_a_file_with_a_byte_order_mark_and_writes_it_without(tmp_path):
    path = tmp_path / "old.toml"
    path.write_bytes(b"\xef\xbb\xbf" + OLD.encode("utf-8"))
    assert migrate(path) is True
    assert path.read_bytes() == NEW.encode("utf-8")


def test_a_toml_file_ending_in_a_byte_order_mark_is_refused_as_tomllib_refuses_it(tmp_path):
    text = TIPPER + "\ufeff"                  # a BOM is only a BOM at the start; anywhere else it is a character
    with pytest.raises(tomllib.TOMLDecodeError):
        tomllib.loads(text)
    path = tmp_path / "tail.toml"
    path.write_bytes(text.encode("utf-8"))
    with pytest.raises(InputError) as info:
        load(path)
    assert [p.source for p in info.value.problems] == [str(path)]


def test_migrate_reports_the_moved_keys_and_the_rest_of_the_file_together():
    bad = OLD.replace('signal = "e1"', 'signal = "e9"').replace('then = { u = "high" }', 'then = { u = "huge" }')
    with pytest.raises(InputError) as info:
        migrate_text(bad, "old.toml")
    where = [(p.source, p.location) for p in info.value.problems]
    assert len(where) == 2 and all(source == "old.toml" for source, _ in where), where
    assert where[0] == ("old.toml", "inputs.e.signal")                  # convert's problem first
    assert "huge" in str(info.value.problems[1])                        # then the validation of the result


def test_migrate_refuses_an_extension_that_is_no_rule_file_in_one_located_line(tmp_path):
    path = tmp_path / "rules.txt"
    with pytest.raises(InputError) as info:
        migrate(path)
    assert [str(p) for p in info.value.problems] == [f"{path}: '{path}': expected a rule base (.toml or .fis)"]


def test_the_old_form_note_names_the_source_and_points_at_the_caller_of_loads():
    with pytest.warns(LegacyFormWarning) as caught:
        loads(OLD, "my rules.toml")
    (w,) = caught.list
    assert str(w.message) == ("my rules.toml: old rule-base form (signal/command inside the variables); it still "
                              "loads, but `workbench migrate my rules.toml` moves them into a [binding] table, "
                              "keeping your comments")
    # this test called loads: the note points here, not into io.py (under mutmut every mutated function
    # is called through a trampoline, one frame more, so the stack level can only be checked outside it)
    assert w.filename == __file__ or "mutmut" in sys.modules


def test_dumps_always_writes_the_type_and_each_variables_resolution():
    sugeno = load(ROOT / "rulebases" / "examples" / "tipper_sugeno.toml")
    assert sugeno.type == "sugeno"
    text = dumps(sugeno)
    assert '\ntype = "sugeno"\n' in text and loads(text) == sugeno
    mamdani = loads(TIPPER)
    assert '\ntype = "mamdani"\n' in dumps(mamdani)
    data = mamdani.model_dump(by_alias=True, exclude_none=True)
    data["inputs"]["service"]["resolution"] = 301
    fine = type(mamdani).model_validate(data)
    text = dumps(fine)
    assert text.count("\nresolution = 301\n") == 1 and loads(text) == fine


def test_rewrite_leaves_a_table_of_defaults_as_it_is():
    text = NEW.replace("[inputs.e]", '[inference]\nor = "max"\n\n[inputs.e]', 1)
    rb = loads(text)
    assert rb.inference == type(rb.inference)()            # the one setting written is the default
    assert rewrite(text, rb) == text


def test_rewrite_to_another_number_of_rules_holds_exactly_the_new_rules():
    rb = loads(TIPPER)
    fewer = rb.model_copy(update={"rules": rb.rules[:2]})
    more = rb.model_copy(update={"rules": [*rb.rules, rb.rules[0].model_copy(update={"weight": 0.5})]})
    for new in (fewer, more):
        out = rewrite(TIPPER, new)
        assert loads(out) == new and out.count("[[rules]]") == len(new.rules)


def test_rewrite_adds_a_changed_aliased_setting_under_its_file_name():
    text = NEW.replace("[inputs.e]", '[inference]\nor = "max"\n\n[inputs.e]', 1)
    rb = loads(text)
    data = rb.model_dump(by_alias=True, exclude_none=True)
    data["inference"]["and"] = "product"                   # `and`: the file's name of the field and_
    new = type(rb).model_validate(data)
    out = rewrite(text, new)
    assert out == text.replace('or = "max"\n', 'or = "max"\nand = "product"\n', 1)
    assert loads(out) == new


def test_rewrite_follows_an_opaque_binding_whatever_shape_its_values_take():
    text = TIPPER + '\n[binding]\nflag = true\nlevel = 3\nmode = {kind = "a"}\n'
    rb = loads(text)
    assert rb.binding == {"flag": True, "level": 3, "mode": {"kind": "a"}}
    assert rewrite(text, rb) == text                                     # a bool compared as it is
    data = rb.model_dump(by_alias=True, exclude_none=True)
    data["binding"] = {"flag": True, "level": {"at": 3}, "mode": "plain"}   # a scalar becomes a table, and back
    new = type(rb).model_validate(data)
    out = rewrite(text, new)
    assert tomllib.loads(out)["binding"] == {"flag": True, "level": {"at": 3}, "mode": "plain"}
    assert loads(out) == new
