"""Reading and writing user files: located syntax errors, deep nesting, atomic writes, writability."""

import os
import stat

import pytest

from workbench.errors import InputError
from workbench.files import check_writable_dir, parse_toml, write_text_atomic


def test_syntax_error_names_line_and_column():
    with pytest.raises(InputError, match=r"a\.toml: line 2, column 4: TOML syntax error"):
        parse_toml("x = 1\ny =\n", "a.toml")


def test_deep_nesting_is_a_located_error_not_a_crash():
    with pytest.raises(InputError, match="a.toml: TOML nested too deeply to read"):
        parse_toml("a = " + "[" * 5000 + "]" * 5000, "a.toml")


@pytest.mark.parametrize("raw, message", [(b"\x00\x01binary", "is a binary file"), (b"\xff\xfe x = 1", "is not UTF-8 text")])
def test_binary_and_non_utf8_files(raw, message):
    with pytest.raises(InputError, match=message):
        parse_toml(raw, "a.toml")


def test_atomic_writes_get_the_usual_permissions(tmp_path):
    """mkstemp makes 0600 files; a written CSV or report must be readable like any other file."""
    mask = os.umask(0o022)
    try:
        import importlib

        import workbench.files as files

        importlib.reload(files)
        files.write_text_atomic(tmp_path / "out.txt", "x")
    finally:
        os.umask(mask)
    assert stat.S_IMODE((tmp_path / "out.txt").stat().st_mode) == 0o644


def test_writability_is_probed_for_real(tmp_path):
    """os.access says yes to root everywhere; the probe really creates (and removes) a file."""
    with pytest.raises(InputError, match="'/proc/wb-test' is not writable"):
        check_writable_dir("/proc/wb-test")
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match="exists and is not a folder"):
        check_writable_dir(tmp_path / "f" / "out")
    assert check_writable_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert list(tmp_path.iterdir()) == [tmp_path / "f"]          # nothing left behind


def test_write_text_atomic_replaces_whole_files(tmp_path):
    write_text_atomic(tmp_path / "a.txt", "one")
    write_text_atomic(tmp_path / "a.txt", "two")
    assert (tmp_path / "a.txt").read_text() == "two" and len(list(tmp_path.iterdir())) == 1
