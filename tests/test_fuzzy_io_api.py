"""``workbench.fuzzy.io`` as a library user meets it: reading refuses what is not a rule file with
one located line, ``.toml`` and ``.fis`` are told apart by extension (any case), writing lays out
only what differs from the defaults and refuses what ``.fis`` cannot hold before writing.

Independent truth: MATLAB's tipper (Fuzzy Logic Toolbox's example, rulebases/examples/tipper.fis)
evaluated at service = 2, food = 1 with the output sampled at 201 points gives 7.01689 (the
value the shipped file's header states; MATLAB's own 101 points give 7.0224, see that file).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from tests.conftest import ROOT
from workbench.errors import InputError
from workbench.fuzzy.io import check_file, dump, dumps, load, loads, migrate, refuse_unwritable
from workbench.fuzzy.legacy import LegacyFormWarning

EXAMPLES = ROOT / "rulebases" / "examples"
TIPPER = 7.01689


def one(info: pytest.ExceptionInfo) -> str:
    assert len(info.value.problems) == 1
    return str(info.value.problems[0])


@pytest.mark.parametrize("name", ["tipper.toml", "tipper.fis"])
def test_the_tipper_loads_from_either_format_and_gives_matlabs_value(name):
    assert load(EXAMPLES / name).evaluate(service=2, food=1)["tip"] == pytest.approx(TIPPER, abs=5e-6)


@pytest.mark.parametrize("fmt", ["fis", ".fis", ".FIS", "FIS"])
def test_loads_reads_fis_text_by_any_spelling_of_the_format(fmt):
    fs = loads((EXAMPLES / "tipper.fis").read_text(encoding="utf-8"), "tipper.fis", fmt)
    assert fs.evaluate(service=2, food=1)["tip"] == pytest.approx(TIPPER, abs=5e-6)


def test_load_takes_an_upper_case_extension_and_a_byte_order_mark(tmp_path):
    path = tmp_path / "TIPPER.FIS"
    path.write_bytes((EXAMPLES / "tipper.fis").read_bytes())
    assert load(path).evaluate(service=2, food=1)["tip"] == pytest.approx(TIPPER, abs=5e-6)
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + (EXAMPLES / "tipper.toml").read_bytes())
    assert load(bom) == load(EXAMPLES / "tipper.toml")


def test_what_is_not_a_text_rule_file_is_refused_in_one_located_line(tmp_path):
    for name, data, message in [
        ("bin.toml", b"name = 1\x00", "is a binary file, not a text rule base"),
        ("latin.toml", b'name = "caf\xe9"', "is not UTF-8 text (byte 11)"),
    ]:
        path = tmp_path / name
        path.write_bytes(data)
        with pytest.raises(InputError) as info:
            load(path)
        assert one(info) == f"{path}: {message}"
    with pytest.raises(InputError) as info:
        load(tmp_path / "rules.json")
    assert one(info) == f"{tmp_path / 'rules.json'}: '{tmp_path / 'rules.json'}': expected a rule base (.toml or .fis)"
    with pytest.raises(InputError) as info:
        load(tmp_path / "missing.toml")
    assert str(tmp_path / "missing.toml") in one(info)
    (tmp_path / "folder.toml").mkdir()
    with pytest.raises(InputError, match="is a folder, expected a rule base"):
        load(tmp_path / "folder.toml")


def test_dumps_leaves_out_defaults_and_empty_texts_but_keeps_the_rest():
    base = load(EXAMPLES / "tipper.toml")
    text = dumps(base)
    assert loads(text) == base
    assert 'join = "and"' not in text and "weight" not in text   # the defaults
    assert text.count('join = "or"') == 2                          # rules 1 and 3 of the tipper
    assert 'description = "MATLAB\'s tipper: tip from service and food"' in text
    assert "author" not in text and "notes" not in text and "unit" not in text
    assert text.count("[[rules]]") == len(base.rules)
    changed = base.model_copy(update={"description": "", "author": "me", "rules": [
        base.rules[0], base.rules[1].model_copy(update={"weight": 0.5, "join": "or"}), *base.rules[2:]]})
    text = dumps(changed)
    assert "description" not in text and 'author = "me"' in text
    assert text.count("weight = 0.5") == 1 and text.count('join = "or"') == 3
    assert loads(text) == changed


def test_dumps_writes_fis_by_any_spelling_and_dump_picks_the_format_by_extension(tmp_path):
    rb = load(EXAMPLES / "tipper.toml")
    for fmt in ("fis", ".FIS"):
        assert dumps(rb, fmt).startswith("[System]")
    dump(rb, tmp_path / "t.fis")
    dump(rb, tmp_path / "t.toml")
    assert (tmp_path / "t.fis").read_text(encoding="utf-8") == dumps(rb, ".fis")
    assert (tmp_path / "t.toml").read_text(encoding="utf-8") == dumps(rb)
    assert load(tmp_path / "t.fis").evaluate(service=2, food=1)["tip"] == pytest.approx(TIPPER, abs=5e-6)


def test_what_fis_cannot_hold_is_refused_before_anything_is_written(tmp_path):
    rb = load(EXAMPLES / "tipper.toml")
    rb = rb.model_copy(update={"name": "it's"})               # a quote ends a .fis string
    with pytest.raises(InputError) as info:
        dump(rb, tmp_path / "paper.fis")
    assert one(info) == (f"{tmp_path / 'paper.fis'}: name: .fis cannot hold the name \"it's\": it contains ' or %; "
                         "rename it first")
    assert not (tmp_path / "paper.fis").exists()
    with pytest.raises(InputError) as info:
        refuse_unwritable(rb, tmp_path / "paper.fis")
    assert one(info).startswith("argument OUT: name: .fis cannot hold")
    refuse_unwritable(rb, tmp_path / "paper.toml")           # TOML holds everything
    with pytest.raises(InputError, match="expected a rule base"):
        refuse_unwritable(rb, tmp_path / "paper.txt")


def test_migrate_refuses_fis_and_writes_out_even_when_nothing_changed(tmp_path):
    with pytest.raises(InputError) as info:
        migrate(EXAMPLES / "tipper.fis")
    assert one(info) == f"{EXAMPLES / 'tipper.fis'}: only TOML rule files have an old form to migrate"
    src = tmp_path / "tipper.toml"
    src.write_bytes((EXAMPLES / "tipper.toml").read_bytes())
    before = src.stat().st_mtime_ns
    assert migrate(src) is False and src.stat().st_mtime_ns == before      # already current: untouched
    assert migrate(src, tmp_path / "copy.toml") is False
    assert (tmp_path / "copy.toml").read_bytes() == src.read_bytes()


def test_check_file_reports_the_old_form_as_one_warning_located_in_the_file(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text((ROOT / "tests" / "data" / "fuzzy" / "operators.toml").read_text(encoding="utf-8"), encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error", LegacyFormWarning)     # check_file records it, never lets it escape
        found = check_file(path)
    notes = [p for p in found if "workbench migrate" in p.message]
    assert len(notes) == 1 and notes[0].severity == "warning" and notes[0].source == str(path)
    assert not notes[0].message.startswith(str(path))
    assert [p for p in check_file(EXAMPLES / "tipper.toml") if "migrate" in p.message] == []
