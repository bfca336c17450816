"""Kept lookup tables are reused only when verified: a file edited, damaged, from another rule
base, a link, or in a folder others can write is never trusted; the next command rebuilds."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import pytest

from workbench.fuzzy import cache, engines
from workbench.fuzzy.fast import build_table
from workbench.fuzzy.inference import compile_systems
from workbench.fuzzy.io import load

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def rb(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(tmp_path / "cache"))
    engines._FAST.clear()
    system = load(ROOT / "rulebases" / "examples" / "tipper.toml")
    yield system
    engines._FAST.clear()


def stored(rb) -> Path:
    tables = [build_table(s, rb.inference.lookup_refinement) for s in compile_systems(rb)]
    path = cache.store(rb, tables)
    assert path is not None and path.exists()
    return path


def rewrite_npz(path: Path, change, keep_digest: bool = False) -> None:
    with np.load(io.BytesIO(path.read_bytes()), allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    change(arrays)
    if not keep_digest:
        body = {k: v for k, v in arrays.items() if k != "digest"}
        arrays["digest"] = np.array(cache._digest(body))
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def test_tables_kept_are_read_back_equal_and_the_folder_is_private(rb) -> None:
    path = stored(rb)
    back = cache.load(rb, compile_systems(rb))
    assert back is not None and back[0].values == build_table(compile_systems(rb)[0], 4).values
    assert (path.parent.stat().st_mode & 0o777) == 0o700
    engine = engines.make_engine(rb, "fast")
    assert engine.tables[0].values == back[0].values


@pytest.mark.parametrize("edit", [
    lambda a: a.__setitem__("values_0", a["values_0"] + 0.5),           # every value edited, digest recomputed
    lambda a: a.__setitem__("values_0", a["values_0"][::-1].copy()),    # another table's values
])
def test_edited_tables_are_caught_by_exact_spot_checks_and_removed(rb, edit) -> None:
    path = stored(rb)
    rewrite_npz(path, edit)
    assert cache.load(rb, compile_systems(rb)) is None and not path.exists()


def test_a_damaged_file_fails_its_digest(rb) -> None:
    path = stored(rb)
    rewrite_npz(path, lambda a: a.__setitem__("bound_0", np.array(0.0)), keep_digest=True)
    assert cache.load(rb, compile_systems(rb)) is None and not path.exists()
    path.write_bytes(b"not a zip")
    assert cache.load(rb, compile_systems(rb)) is None


def test_another_rule_bases_file_under_this_key_is_rejected(rb) -> None:
    other = load(ROOT / "rulebases" / "examples" / "tipping.toml")
    target = cache.folder() / "tables" / f"{cache.key(rb)}.npz"
    source = stored(other)
    os.replace(source, target)          # a file made for the tipping system, planted under the tipper's key
    assert cache.load(rb, compile_systems(rb)) is None


def test_links_and_open_folders_are_not_used(rb, tmp_path: Path) -> None:
    path = stored(rb)
    real = tmp_path / "elsewhere.npz"
    os.replace(path, real)
    path.symlink_to(real)
    assert cache.load(rb, compile_systems(rb)) is None
    path.unlink()
    os.replace(real, path)
    os.chmod(path.parent, 0o777)
    assert cache.load(rb, compile_systems(rb)) is None
    os.chmod(path.parent, 0o700)
    assert cache.load(rb, compile_systems(rb)) is not None


def test_the_cache_can_be_turned_off(rb, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", "off")
    assert cache.folder() is None and cache.store(rb, [None]) is None and cache.load(rb, compile_systems(rb)) is None
