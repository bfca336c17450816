"""Built lookup tables kept between commands, keyed by the rule base's content, verified on reading.

Building the fast engine's tables takes most of a short command's time, so they are kept in a
per-user folder (``$WORKBENCH_CACHE_DIR``, else ``$XDG_CACHE_HOME/wmr-workbench``, else
``~/.cache/wmr-workbench``; ``WORKBENCH_CACHE_DIR=off`` turns the cache off) under a key that
hashes the rule base's content, the format version and the source of every module that computes
a table value. Nothing read back is trusted blindly:

- the folder must be owned by this user and closed to others (mode 0700; created so), and the
  file a regular file (not a link) of bounded size, else it is not used;
- the file carries the SHA-256 of its table data, checked on reading (a damaged file is removed);
- at every read, table points chosen at random (not predictable from the file) are evaluated
  exactly and must equal the stored values, so a file holding another rule base's or an older
  engine's tables, or edited values, is rejected and rebuilt.
"""

from __future__ import annotations

import hashlib
import math
import io
import json
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np

from workbench.fuzzy.definition import RuleBase, to_data
from workbench.fuzzy.fast import Table
from workbench.fuzzy.inference import System, values_and_activations

FORMAT = 1
#: largest cache file read back [bytes].
MAX_BYTES = 64 * 1024 * 1024
#: table points re-evaluated exactly at every read, per table.
SPOT_CHECKS = 12
_SOURCES = ("definition.py", "membership.py", "hedges.py", "operators.py", "inference.py", "defuzzify.py",
            "sugeno.py", "fast.py")


def _fingerprint() -> str:
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in _SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()


_CODE = _fingerprint()


def folder() -> Path | None:
    """The cache folder, or None when the cache is off."""
    env = os.environ.get("WORKBENCH_CACHE_DIR")
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "wmr-workbench"


def key(rb: RuleBase) -> str:
    """The cache key of ``rb``'s tables: its content, the format and the engine's source."""
    text = json.dumps(to_data(rb), sort_keys=True, ensure_ascii=True)
    return hashlib.sha256(f"{FORMAT}\n{_CODE}\n{text}".encode()).hexdigest()


def _private(path: Path) -> bool:
    try:
        st = path.lstat()
    except OSError:
        return False
    return stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() and not st.st_mode & 0o077


def _tables_dir(create: bool) -> Path | None:
    base = folder()
    if base is None:
        return None
    d = base / "tables"
    if create and not d.exists():
        try:
            base.mkdir(mode=0o700, parents=True, exist_ok=True)
            d.mkdir(mode=0o700, exist_ok=True)
        except OSError:
            return None
    return d if _private(base) and _private(d) else None


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        h.update(name.encode() + np.ascontiguousarray(arrays[name]).tobytes())
    return h.hexdigest()


def _verified(system: System, table: Table, rng: np.random.Generator) -> bool:
    """Whether randomly chosen points of ``table`` equal the exact evaluation there."""
    values = np.asarray(table.values)
    flat = rng.integers(0, values.size, SPOT_CHECKS)
    index = np.unravel_index(flat, table.size)
    # the very points the table was built at (build_table's linspace axes): lo + i · step differs
    # from them by an ulp of the universe, which moves a steep output by more than the tolerance
    xs = [np.linspace(u[0], u[-1], n)[i] for u, n, i in zip(system.in_universe, table.size, index)]
    exact = values_and_activations(system, xs)[0]
    stored = values[flat]
    same_nan = np.isnan(exact) == np.isnan(stored)
    ok = np.isnan(exact) | (np.abs(exact - stored) <= 1e-12 * (1.0 + np.abs(exact)))
    return bool(np.all(same_nan & ok))


def load(rb: RuleBase, systems: list[System]) -> list[Table | None] | None:
    """The cached tables of ``rb`` (one per system, None where none was built), verified, or None."""
    d = _tables_dir(create=False)
    if d is None:
        return None
    path = d / f"{key(rb)}.npz"
    try:
        st = path.lstat()
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_BYTES or st.st_uid != os.getuid():
            return None
        raw = path.read_bytes()
        with np.load(io.BytesIO(raw), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError):
        return None
    digest = str(arrays.pop("digest", np.array("")))
    if digest != _digest(arrays) or int(arrays.get("count", np.array(-1))) != len(systems):
        path.unlink(missing_ok=True)
        return None
    rng = np.random.default_rng(int.from_bytes(os.urandom(8), "little"))
    tables: list[Table | None] = []
    for k, system in enumerate(systems):
        if f"values_{k}" not in arrays:
            tables.append(None)
            continue
        t = Table(tuple(float(v) for v in arrays[f"lo_{k}"]), tuple(float(v) for v in arrays[f"step_{k}"]),
                  tuple(int(v) for v in arrays[f"size_{k}"]), arrays[f"values_{k}"].tolist(), None, system)
        bound = float(arrays[f"bound_{k}"])
        t.bound = bound if bound == bound else None     # NaN: not measured when stored, measured when read
        if len(t.size) != len(system.inputs) or int(np.prod(t.size)) != len(t.values) or not _verified(system, t, rng):
            path.unlink(missing_ok=True)
            return None
        tables.append(t)
    return tables


def store(rb: RuleBase, tables: list[Table | None]) -> Path | None:
    """Keep ``tables`` for ``rb`` (atomically); the path, or None when the cache is off or unusable."""
    from workbench.files import write_atomic

    d = _tables_dir(create=True)
    if d is None:
        return None
    arrays: dict[str, Any] = {"count": np.array(len(tables))}
    for k, t in enumerate(tables):
        if t is not None:
            arrays.update({f"lo_{k}": np.array(t.lo), f"step_{k}": np.array(t.step), f"size_{k}": np.array(t.size),
                           f"values_{k}": np.array(t.values),
                           f"bound_{k}": np.array(math.nan if t.bound is None else t.bound)})
    arrays["digest"] = np.array(_digest(arrays))
    path = d / f"{key(rb)}.npz"
    try:
        write_atomic(path, lambda fh: np.savez(fh, **arrays), mode="wb")
    except OSError:
        return None
    return path
