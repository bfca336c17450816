"""Files a controller reads (rule bases, MPC settings), carried as text so remote workers need
no shared folder, and rule-base variants made by setting a value at a location.

Controllers read a path, so a worker writes each text into a :class:`RunFiles` folder before it
builds a controller: a folder private to this process (mode 0700, unpredictable name) made for
this run or chunk and removed afterwards, even after a failure or Ctrl-C. Nothing on disk that
this run did not write is ever read in place of a task's text (an earlier design kept a shared
per-user cache named by hash and reused whatever it found there), and the hash each controller
records of the file it read is checked against the task's text before the controller runs.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping

from workbench.errors import InputError, Problem, SimulationError
from workbench.files import parse_toml, read_user_text, sha256_text, write_text_atomic
from workbench.folders import PrivateFolder
from workbench.sweep import locations as loc

#: controller → its options that name a file.
FILE_OPTIONS: dict[str, tuple[str, ...]] = {"fuzzy": ("rulebase",), "mpc": ("settings",), "mpc_qp": ("settings",)}


def base_files(controller: str, options: dict[str, Any], base: Path, source: str = "sweep spec") -> dict[str, str]:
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
        out[key] = read_user_text(path, "rulebase" if key == "rulebase" else "mpc", source=source,
                                  location=f"options.{controller}.{key}")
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


class RunFiles(PrivateFolder):
    """The files of one run (or one worker's chunk) in a private folder; see the module docstring."""

    def __init__(self) -> None:
        super().__init__()
        self._written: dict[str, Path] = {}

    def file(self, text: str, suffix: str = ".toml") -> Path:
        """A file holding ``text``, written by this object (the same text gives the same file)."""
        name = f"{sha256_text(text)[:20]}{suffix}"
        if name not in self._written:
            self._written[name] = self.write(name, text.encode("utf-8"))
        return self._written[name]

    def options(self, options: Mapping[str, Any], files: Mapping[str, str]) -> dict[str, Any]:
        """``options`` with each file option pointing at this run's copy of its text."""
        return dict(options, **{k: str(self.file(v)) for k, v in files.items()})


def check_read(controller: Any, files: Mapping[str, str], what: str) -> None:
    """Raise :class:`~workbench.errors.SimulationError` unless every file ``controller`` recorded as
    read (``params["<option>_sha256"]``) holds exactly the task's text for that option."""
    params = getattr(controller, "params", {})
    for key, text in files.items():
        seen = params.get(f"{key}_sha256")
        if seen is not None and seen != sha256_text(text):
            raise SimulationError(f"{what}: the {key} file changed between writing and reading it "
                                  f"(sha256 {str(seen)[:12]}, expected {sha256_text(text)[:12]}); not run")
