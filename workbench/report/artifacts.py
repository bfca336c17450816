"""Reuse of report artifacts (figures, per-run tables) whose inputs did not change.

Each artifact is a set of files made by one drawing call and keyed by the hash of what it shows
(the run keys behind it, a rule base's hash, the workbench version). When the previous report in
the output folder holds the same key, its files are copied instead of drawn again; the keys are
recorded in ``manifest.json`` under ``artifacts``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any, Callable

import workbench
from workbench.files import sha256_text


def previous_keys(out: Path) -> dict[str, dict[str, Any]]:
    """Artifacts (key and files) of the report already in ``out`` (none if absent or unreadable)."""
    try:
        found = json.loads((out / "manifest.json").read_text(encoding="utf-8")).get("artifacts", {})
    except (OSError, ValueError, AttributeError):
        return {}
    return {k: v for k, v in found.items() if isinstance(v, dict) and "key" in v and "files" in v}


class Artifacts:
    """Make-or-copy for the files of a report being written into ``folder``."""

    def __init__(self, folder: Path, previous: Path | None):
        self.folder = folder
        self.previous = previous
        self.old = previous_keys(previous) if previous is not None else {}
        self.made: dict[str, dict[str, Any]] = {}
        self.reused: list[str] = []

    @staticmethod
    def key(*parts: Any) -> str:
        """Key of an artifact from what determines it (plus the workbench version)."""
        return sha256_text(json.dumps([workbench.__version__, *parts], sort_keys=True, default=str))[:20]

    def make(self, name: str, key: str, draw: Callable[[], list[str]]) -> list[str]:
        """The files of artifact ``name``: copied from the previous report if it had ``key`` there,
        else written by ``draw()`` (which returns their paths relative to the report)."""
        old = self.old.get(name)
        if self.previous is not None and old is not None and old["key"] == key \
                and all((self.previous / f).is_file() for f in old["files"]):
            for f in old["files"]:
                (self.folder / f).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(self.previous / f, self.folder / f)
            self.reused.append(name)
            files = list(old["files"])
        else:
            files = list(draw())
        self.made[name] = {"key": key, "files": files}
        return files
