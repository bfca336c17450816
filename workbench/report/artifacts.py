"""Reuse of report artifacts (figures, per-run tables) whose inputs did not change, and the
staging folder a report is written into.

Each artifact is a set of files made by one drawing call and keyed by the hash of what it shows
(the run keys behind it, a rule base's hash, the workbench version). When the previous report in
the output folder holds the same key, its files are copied instead of drawn again; the keys and
the SHA-256 of every file are recorded in ``manifest.json`` under ``artifacts``. The previous
report is not trusted for more than that: a file is reused only if its name is a plain relative
path inside the report, it is a regular file (not a link), and its bytes still have the recorded
hash; anything else is drawn again.

A report is written into a staging folder beside its output (:func:`staging`), named after the
process that writes it, with the ordinary permissions of an output folder (the umask's, not
``mkdtemp``'s 0700). Staging folders of reports that were killed (``kill -9``) are removed by the
next report into the same place (:func:`workbench.folders.clean_stale`: a dead process on this
host, or untouched for an hour).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Callable

from workbench._version import __version__
from workbench.files import sha256_text
from workbench.folders import clean_stale
from workbench.folders import staging as _staging

#: Staging folders of earlier versions (``mkdtemp``'s eight characters) and left-over old reports.
_LEGACY = r"[a-z0-9_]{8}|old-[0-9]+"


def staging(out: Path) -> Path:
    """A new staging folder for the report ``out`` (see the module docstring); stale ones of killed
    reports into ``out`` are removed first."""
    clean_stale(out.parent, f".{out.name}.", _LEGACY)
    return _staging(out.parent, f".{out.name}.")


def _plain(name: Any) -> bool:
    """Whether ``name`` is a relative path that stays inside the report folder."""
    if not isinstance(name, str) or not name or "\\" in name or "\x00" in name:
        return False
    p = Path(name)
    return not p.is_absolute() and ".." not in p.parts


def previous_keys(out: Path) -> dict[str, dict[str, Any]]:
    """Artifacts (key, files and their hashes) of the report already in ``out`` (none if absent or
    unreadable; entries that do not name plain files with hashes are left out)."""
    try:
        found = json.loads((out / "manifest.json").read_text(encoding="utf-8")).get("artifacts", {})
    except (OSError, ValueError, AttributeError):
        return {}
    if not isinstance(found, dict):
        return {}
    good = {}
    for name, v in found.items():
        if not (isinstance(v, dict) and isinstance(v.get("key"), str) and isinstance(v.get("files"), list)
                and isinstance(v.get("sha256"), dict)):
            continue
        if all(_plain(f) and isinstance(v["sha256"].get(f), str) for f in v["files"]):
            good[name] = v
    return good


def _verified(folder: Path, name: str, digest: str) -> bytes | None:
    """The bytes of ``folder/name`` if it is a regular file (not a link) with SHA-256 ``digest``."""
    path = folder / name
    try:
        if path.is_symlink() or not path.is_file() or any(p.is_symlink() for p in path.parents if folder in p.parents):
            return None
        data = path.read_bytes()
    except OSError:
        return None
    return data if hashlib.sha256(data).hexdigest() == digest else None


def unchanged(folder: Path, name: str) -> bool:
    """Whether the files the report in ``folder`` recorded as artifact ``name`` are all still there
    with the bytes it wrote (runs are reused from a previous report only then)."""
    entry = previous_keys(folder).get(name)
    return entry is not None and all(_verified(folder, f, entry["sha256"][f]) is not None for f in entry["files"])


#: Files of artifacts a warm process drew or copied: (name, key) → {file: bytes}; see ``store``.
Store = dict[tuple[str, str], dict[str, bytes]]


class Artifacts:
    """Make-or-copy for the files of a report being written into ``folder``.

    ``mode`` says what happens to an artifact that must be drawn and whose files are known in
    advance (``make(..., files=[...])``, the figures): ``"now"`` draws it at once; ``"defer"``
    queues it for :meth:`finish`, which draws the queue on forked processes (:mod:`~workbench.report.render`);
    ``"skip"`` queues it and never draws it (the preview of ``--serve``: those figures are marked
    as being redrawn); ``"lazy"`` queues it for :meth:`renderer`, which draws the queue in the
    background, wanted files first. Artifacts whose files are read while the report is written
    (tables) are always made at once.

    ``store`` (a warm process's, :class:`Store`) holds the files of artifacts made before, by name
    and key: they are written from there (no read and hash of the previous report), and every
    artifact made or copied is added to it."""

    def __init__(self, folder: Path, previous: Path | None, mode: str = "now", store: Store | None = None):
        self.folder = folder
        self.previous = previous
        self.mode = mode
        self.old = previous_keys(previous) if previous is not None else {}
        self.made: dict[str, dict[str, Any]] = {}
        self.reused: list[str] = []
        self.pending: list[tuple[str, str, Callable[[], list[str]], list[str]]] = []
        self.store = store
        self._code: str | None = None

    def key(self, *parts: Any, code: str | None = None) -> str:
        """Key of an artifact from what determines it, the workbench version and the fingerprint
        of the code that makes it (default: the report layer's, :func:`keys.report_code`, taken
        once per report being written)."""
        if code is None:
            if self._code is None:
                from workbench.report.keys import report_code

                self._code = report_code()
            code = self._code
        return sha256_text(json.dumps([__version__, code, *parts], sort_keys=True, default=str))[:20]

    def _copy(self, old: dict[str, Any]) -> bool:
        """Copy the previous report's files of one artifact if every one of them is verified."""
        if self.previous is None:
            return False
        data = {f: _verified(self.previous, f, old["sha256"][f]) for f in old["files"]}
        if any(v is None for v in data.values()):
            return False
        for f, content in data.items():
            target = self.folder / f
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(content)   # type: ignore[arg-type]
        return True

    def record(self, name: str, files: list[str]) -> None:
        """Record files written outside :meth:`make` (the report's runs.csv and steps.csv), with
        their hashes, so the next report can tell whether they are still what this one wrote."""
        self.made[name] = {"key": "", "files": list(files),
                           "sha256": {f: hashlib.sha256((self.folder / f).read_bytes()).hexdigest() for f in files}}

    def make(self, name: str, key: str, draw: Callable[[], list[str]], files: list[str] | None = None) -> list[str]:
        """The files of artifact ``name``: copied from the previous report if it had ``key`` there
        and its files are unchanged, else written by ``draw()`` (which returns their paths
        relative to the report) — at once, or later (see the class docstring) when ``files``
        names them in advance."""
        old = self.old.get(name)
        kept = self.store.get((name, key)) if self.store is not None else None
        if kept is not None:
            for f, content in kept.items():
                (self.folder / f).parent.mkdir(parents=True, exist_ok=True)
                (self.folder / f).write_bytes(content)
            self.reused.append(name)
            made = list(kept)
        elif old is not None and old["key"] == key and self._copy(old):
            self.reused.append(name)
            made = list(old["files"])
        elif files is not None and self.mode != "now":
            self.pending.append((name, key, draw, list(files)))
            return list(files)
        else:
            made = list(draw())
        self._record(name, key, made)
        return made

    def _record(self, name: str, key: str, files: list[str]) -> None:
        data = {f: (self.folder / f).read_bytes() for f in files}
        self.made[name] = {"key": key, "files": files, "sha256": {f: hashlib.sha256(b).hexdigest() for f, b in data.items()}}
        if self.store is not None:
            self.store[(name, key)] = data

    def renderer(self, eager: bool = True) -> Any:
        """A :class:`~workbench.report.render.Renderer` of the queued artifacts (not started; its
        draws are recorded by :meth:`adopt`; not ``eager``: it draws only the files asked for)."""
        from workbench.report.render import Renderer

        jobs, self.pending = self.pending, []
        return Renderer(self.folder, jobs, eager=eager)

    def adopt(self, renderer: Any) -> None:
        """Record the artifacts ``renderer`` drew (waiting for all of them; raises a draw's error)."""
        for (name, key, _, _), got in zip(renderer.jobs, renderer.wait()):
            self._record(name, key, list(got))

    def finish(self, progress: Callable[[str], None] | None = None) -> None:
        """Draw the queued artifacts now, on forked worker processes where there are several and
        the platform forks (Linux), else here, one after the other."""
        if not self.pending:
            return
        r = self.renderer()
        if progress:
            progress(f"drawing {len(r.jobs)} figure(s) on {r.processes} process(es)")
        self.adopt(r)

    def files(self) -> dict[str, str]:
        """Each file of the artifacts made or queued so far → its artifact's key."""
        out = {f: v["key"] for v in self.made.values() for f in v["files"]}
        out.update({f: key for _, key, _, files in self.pending for f in files})
        return out
