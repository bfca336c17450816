"""Two things the fast engine's builder must do that its other tests leave open: read the tables a
previous process stored on disk instead of building them again, and tell apart tables whose arrays
differ anywhere, also in arrays too long for NumPy's ``repr`` to print in full (it elides the
middle of arrays of more than 1000 values, so a key made from that text would collide)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.test_fuzzy_engines_keys import TEXT
from workbench.fuzzy import engines
from workbench.fuzzy.inference import compile_systems
from workbench.fuzzy.io import loads


def test_a_tuple_of_long_arrays_that_differ_only_in_the_middle_gives_another_key():
    y, _ = compile_systems(loads(TEXT))
    long = np.linspace(0.0, 1.0, 2001)
    other = long.copy()
    other[1000] += 0.25                                   # one value in the middle
    assert repr((long,)) == repr((other,))                # what NumPy prints cannot tell them apart
    a, b = dataclasses.replace(y, in_mf=(long,)), dataclasses.replace(y, in_mf=(other,))
    assert engines._system_key(a, 4) != engines._system_key(b, 4)
    assert engines._system_key(a, 4) == engines._system_key(dataclasses.replace(y, in_mf=(long.copy(),)), 4)


def test_tables_stored_on_disk_are_read_back_and_not_built_again(monkeypatch, tmp_path):
    import workbench.fuzzy.fast as fast

    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(engines, "_FAST", {})
    monkeypatch.setattr(engines, "_TABLES", {})
    rb = loads(TEXT)
    first = engines.make_engine(rb, "fast")                # builds both tables and stores them
    assert any((tmp_path / "cache").rglob("*")), "nothing was stored"
    monkeypatch.setattr(engines, "_FAST", {})              # a new process: nothing built in memory
    monkeypatch.setattr(engines, "_TABLES", {})

    def refuse(*args, **kwargs):
        raise AssertionError("a table was built although the disk cache holds it")

    monkeypatch.setattr(fast, "build_table", refuse)
    again = engines.make_engine(rb, "fast")
    assert again is not first and engines._TABLES == {}
    x = {"x": np.linspace(0.0, 1.0, 11)}
    for name, values in again.evaluate(x).items():       # the stored tables are the built ones, value for value
        np.testing.assert_array_equal(values, first.evaluate(x)[name])
    with pytest.raises(AssertionError, match="a table was built"):
        engines.make_engine(rb.model_copy(update={"name": "another"}), "fast")   # another key: nothing stored
