"""Files a controller reads (rule bases, MPC settings), carried as text so remote workers need
no shared folder, and rule-base variants made by setting a value at a location."""

from __future__ import annotations

import copy
import os
import tempfile
from pathlib import Path
from typing import Any

from workbench.errors import InputError, Problem
from workbench.files import parse_toml, sha256_text, write_text_atomic
from workbench.sweep import locations as loc

#: controller → its options that name a file.
FILE_OPTIONS: dict[str, tuple[str, ...]] = {"fuzzy": ("rulebase",), "mpc": ("settings",), "mpc_qp": ("settings",)}


def base_files(controller: str, options: dict[str, Any], base: Path) -> dict[str, str]:
    """Texts of the files ``controller`` reads with ``options`` (paths relative to ``base``);
    the fuzzy controller's default rule base is read too, so its hash enters the run id."""
    out: dict[str, str] = {}
    for key in FILE_OPTIONS.get(controller, ()):
        value = options.get(key)
        if value is None and controller == "fuzzy":
            from workbench.controllers.fuzzy import default_rulebase

            path = default_rulebase()
        elif value is None:
            continue
        else:
            path = Path(value) if Path(value).is_absolute() else base / value
        try:
            out[key] = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise InputError(Problem(f"options.{controller}.{key}", "", f"cannot read '{path}': {exc.strerror}")) from None
    return out


def rulebase_variant(text: str, edits: list[tuple[list[str | int], Any]], source: str) -> tuple[str, dict[str, Any]]:
    """The rule base ``text`` with ``edits`` applied (``[..., "scale"]`` scales a variable), as
    validated TOML text and as data. Problems are located in ``source``."""
    data = parse_toml(text, "rulebase")
    if not edits:
        return text, data
    for path, value in edits:
        if path[-1] == "scale" and len(path) == 3:
            if not isinstance(value, (int, float)) or isinstance(value, bool) or value <= 0:
                raise InputError(Problem(source, "scale", f"must be a number > 0, got {value!r}"))
            data = copy.deepcopy(data)
            group, var = str(path[0]), str(path[1])
            data[group][var] = loc.scale_variable(data[group][var], float(value))
        else:
            data = loc.set_path(data, path, value)
    import tomli_w

    from workbench.fuzzy.definition import dumps, loads

    return dumps(loads(tomli_w.dumps(data), "rulebase")), data


def materialise(text: str, suffix: str = ".toml") -> Path:
    """A file holding ``text`` (in a per-user cache folder, named by its hash) for controllers that
    read a path."""
    folder = Path(tempfile.gettempdir()) / f"workbench-sweep-{os.getuid() if hasattr(os, 'getuid') else 0}"
    path = folder / f"{sha256_text(text)[:20]}{suffix}"
    if not path.exists():
        write_text_atomic(path, text)
    return path
