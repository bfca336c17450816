"""The grading output folder (``--out``): written whole or not at all, and only what grading itself
wrote is ever replaced or removed.

Every file of a grading is first written into a staging folder inside ``--out``
(``.grade-tmp-<pid>-<host>-…``). Only when all of them are written are they moved into place,
one rename each, and ``grade.json`` records which files this grading wrote. So a full disk, an
error or Ctrl-C while writing leaves the previous outputs exactly as they were (the error names
the file that could not be written), and a later grading can tell its own files from anyone
else's: files an earlier grading wrote and this one did not (the feedback folders of students
who are not in this class, an old ``teacher/values.csv``) are removed, and anything no grading
wrote is left alone and reported.
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from workbench.files import write_atomic
from workbench.folders import clean_stale, staging

#: Which files of ``--out`` grading wrote (relative paths), so that only those are ever replaced.
MANIFEST = "grade.json"
_STAGING = ".grade-"


def _relative(name: str) -> bool:
    p = Path(name)
    return bool(name) and not p.is_absolute() and ".." not in p.parts and p.parts[0] != MANIFEST


def previous_files(out: Path) -> list[str] | None:
    """The files the last grading wrote into ``out`` (None if no readable ``grade.json`` says so)."""
    try:
        data = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    files = data.get("files") if isinstance(data, dict) else None
    if not isinstance(files, list):
        return None
    return [f for f in files if isinstance(f, str) and _relative(f)]


@dataclass
class Outcome:
    """What :meth:`GradeOutput.commit` did."""

    written: list[Path] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)    # files of an earlier grading that this one did not write
    foreign: list[str] = field(default_factory=list)    # entries under submissions/ no grading wrote (left alone)

    def notes(self, out: Path) -> list[str]:
        """One line per thing the user should know about the folder."""
        lines = []
        gone = sorted({Path(f).parts[1] for f in self.removed if Path(f).parts[0] == "submissions" and len(Path(f).parts) > 2})
        if gone:
            lines.append(f"note: removed the feedback of {len(gone)} submission(s) of an earlier grading that are not "
                         f"in this one: {', '.join(gone)}")
        if self.foreign:
            lines.append(f"note: {out / 'submissions'} also holds {', '.join(sorted(self.foreign))}, not written by "
                         "workbench grade (or by a version without grade.json): left as is; remove them or use another --out")
        return lines


class GradeOutput:
    """Stage every file of one grading, then move them into ``out`` together (see the module docstring)."""

    def __init__(self, out: Path):
        self.out = out
        self.files: list[str] = []
        self._stage: Path | None = None

    @property
    def stage(self) -> Path:
        if self._stage is None:
            self.out.mkdir(parents=True, exist_ok=True)
            clean_stale(self.out, _STAGING)
            self._stage = staging(self.out, _STAGING)
        return self._stage

    def path(self, relative: str) -> Path:
        """Where ``relative`` will end up (for links between pages)."""
        return self.out / relative

    def put(self, relative: str, data: str | bytes) -> Path:
        """Stage one file; an error writing it names the file's final place in ``--out``."""
        if not _relative(relative):
            raise ValueError(f"not a relative path inside the output: {relative!r}")
        target = self.stage / relative
        mode = "wb" if isinstance(data, bytes) else "w"
        try:
            write_atomic(target, lambda fh: fh.write(data), mode=mode)
        except OSError as exc:
            raise OSError(exc.errno, f"{exc.strerror or exc}; nothing was changed in {self.out}",
                          str(self.out / relative)) from None
        self.files.append(relative)
        return self.out / relative

    def discard(self) -> None:
        if self._stage is not None:
            shutil.rmtree(self._stage, ignore_errors=True)
            self._stage = None

    def commit(self) -> Outcome:
        """Move the staged files into place, remove the earlier grading's files this one did not
        write, record ``grade.json``; returns what was done."""
        stage = self.stage
        for rel in self.files:   # before anything moves: every target must be free to take a file
            for parent in [*reversed(Path(rel).parents[:-1]), Path(rel)]:
                here = self.out / parent
                if parent != Path(rel) and (here.is_file() or here.is_symlink()):
                    raise OSError(20, "exists and is not a folder; nothing was changed", str(here))
            if (self.out / rel).is_dir() and not (self.out / rel).is_symlink():
                raise OSError(21, "is a folder, not a file grading wrote; nothing was changed", str(self.out / rel))
        old = previous_files(self.out) or []
        mine = set(old) | set(self.files)
        self._record(sorted(mine))   # first: every file about to land here is already on record as ours
        for rel in self.files:
            target = self.out / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / rel, target)
        outcome = Outcome([self.out / f for f in self.files])
        for rel in sorted(set(old) - set(self.files)):
            target = self.out / rel
            if target.is_file() or target.is_symlink():
                target.unlink()
                outcome.removed.append(rel)
        self._prune(old)
        self._record(sorted(self.files))
        shutil.rmtree(stage, ignore_errors=True)
        self._stage = None
        subs = self.out / "submissions"
        if subs.is_dir():
            ours = {Path(f).parts[1] for f in self.files if Path(f).parts[0] == "submissions" and len(Path(f).parts) > 1}
            outcome.foreign = [p.name for p in subs.iterdir() if p.name not in ours]
        outcome.written.append(self.out / MANIFEST)
        return outcome

    def _prune(self, old: list[str]) -> None:
        """Remove folders of earlier files that are now empty (deepest first; never ``out`` itself)."""
        folders = {self.out / Path(f).parent for f in old if Path(f).parent != Path(".")}
        for folder in sorted(folders, key=lambda p: len(p.parts), reverse=True):
            while folder != self.out and folder.is_dir() and not folder.is_symlink() and not any(folder.iterdir()):
                folder.rmdir()
                folder = folder.parent

    def _record(self, files: list[str]) -> None:
        write_atomic(self.out / MANIFEST, lambda fh: fh.write(json.dumps({"written_by": "workbench grade",
                                                                          "files": files}, indent=1) + "\n"))

    def __enter__(self) -> "GradeOutput":
        return self

    def __exit__(self, kind: Any, exc: Any, tb: Any) -> None:
        self.discard()
