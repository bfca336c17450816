"""Old-form files still load with one note; ``workbench migrate`` and ``rewrite`` change only what
they must (every comment kept); a migrated file evaluates and drives the robot exactly as before."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from tests.conftest import ROOT, run_cli
from workbench.errors import InputError
from workbench.fuzzy.io import dumps, load, loads, migrate, migrate_text, rewrite
from workbench.fuzzy.legacy import LegacyFormWarning

OLD = (ROOT / "tests" / "data" / "fuzzy" / "operators.toml").read_text()
# the shipped exercises before they were migrated (exercises/ now holds the new form)
EXERCISE_STARTERS = sorted((ROOT / "tests" / "data" / "fuzzy" / "old_form").glob("*.toml"))


def comments(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip().startswith("#")]


def test_old_form_loads_with_one_note_and_the_same_meaning(tmp_path: Path) -> None:
    path = tmp_path / "old.toml"
    path.write_text(OLD)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rb = load(path)
    notes = [w for w in caught if issubclass(w.category, LegacyFormWarning)]
    assert len(notes) == 1 and "workbench migrate" in str(notes[0].message) and "\n" not in str(notes[0].message)
    assert rb.binding == {"inputs": {"e1": "e1", "e3": "e3"}, "outputs": {"u": {"command": "omega", "default": 0.0}},
                          "no_rule_fired": "hold"}
    assert not hasattr(rb.inputs["e1"], "signal") and not hasattr(rb.outputs["u"], "command")   # the shims are gone


@pytest.mark.parametrize("path", EXERCISE_STARTERS, ids=[p.stem for p in EXERCISE_STARTERS])
def test_migrate_keeps_every_comment_and_the_system(path: Path, tmp_path: Path) -> None:
    text = path.read_text()
    new, changed = migrate_text(text, str(path))
    assert changed and comments(text) == [c for c in comments(new) if "workbench migrate" not in c and
                                          "it here from the variables" not in c]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LegacyFormWarning)
        before = loads(text, "old.toml")
    after = loads(new, "new.toml")
    assert after == before
    assert migrate_text(new, "new.toml") == (new, False)                 # idempotent


def test_migrate_writes_in_place_and_refuses_an_invalid_file_untouched(tmp_path: Path) -> None:
    good, bad = tmp_path / "good.toml", tmp_path / "bad.toml"
    good.write_text(OLD)
    bad.write_text(OLD.replace('signal = "e1"', 'signal = "e9"'))
    assert migrate(good) is True and "[binding]" in good.read_text() and "signal" not in good.read_text()
    before = bad.read_text()
    with pytest.raises(InputError, match=r"bad.toml: inputs.e1.signal: must be one of"):
        migrate(bad)
    assert bad.read_text() == before
    res = run_cli("migrate", str(bad))
    assert res.returncode == 2 and "inputs.e1.signal" in res.stderr and "Traceback" not in res.stderr


def test_rewrite_changes_only_what_differs() -> None:
    """A tool that edits a rule file (tuning later) keeps its comments and layout."""
    text = (ROOT / "rulebases" / "paper.toml").read_text()
    rb = load(ROOT / "rulebases" / "paper.toml")
    data = rb.model_dump(by_alias=True, exclude_none=True)
    data["inputs"]["range_error"]["terms"]["Z"]["params"] = [0.0, 0.0, 0.012]
    data["inference"]["resolution"] = 301
    new = rewrite(text, loads(dumps(type(rb).model_validate(data)), "edited"))
    changed = [(a, b) for a, b in zip(text.splitlines(), new.splitlines()) if a != b]
    assert len(text.splitlines()) == len(new.splitlines()) and len(changed) == 2, changed
    assert comments(new) == comments(text)
    assert loads(new, "x.toml").inputs["range_error"].terms["Z"].params == [0.0, 0.0, 0.012]


def test_dumps_lays_the_file_out_like_the_shipped_ones() -> None:
    """paper.toml -> .fis -> .toml no longer doubles the file (issue 13: 147 lines became 295)."""
    rb = load(ROOT / "rulebases" / "paper.toml")
    text = dumps(rb)
    lines = [line for line in (ROOT / "rulebases" / "paper.toml").read_text().splitlines() if line and not line.startswith("#")]
    assert len([line for line in text.splitlines() if line]) <= len(lines) + 10
    assert 'terms.Z = {shape = "trimf", params = [0.0, 0.0, 0.01]}' in text
