"""Folders a command writes: one writer at a time, staging folders that name their owner, and the
clean-up of what a killed run left behind.

- :class:`FolderLock` — an exclusive lock on an output folder (``sweep``, ``grade``): a second
  writer is refused with a message naming the holder (pid, host, start time, command). The lock
  is ``flock`` on ``<folder>/.workbench.lock``, so the kernel releases it when its holder dies,
  however it dies; the holder's description in the file is then stale and the next writer takes
  the lock over with a note.
- :func:`staging` — a temporary folder beside (or inside) an output, named
  ``<prefix>tmp-<pid>-<host>-<random>``, so a later run can prove it stale;
  :func:`clean_stale` removes such folders whose process is dead on this host, or which have not
  been touched for :data:`STALE_AFTER_S` (folders of other hosts, and the unnamed folders of
  older versions).
- :class:`PrivateFolder` — a folder only this process's user can enter (mode 0700, unpredictable
  name), for files the workbench writes and then hands to code that reads a path; removed on close.

A killed process (``kill -9``, power loss) can leave a lock file and a staging folder; both are
provably stale afterwards and are taken over or removed by the next run. Nothing here removes a
folder it cannot prove is its own: the name must match, the owner must be this user, and the
process must be dead or the folder old.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import hashlib
import json
import os
import re
import shutil
import socket
import sys
import tempfile
import time
from pathlib import Path
from types import TracebackType
from typing import Any, Self

from workbench.errors import InputError, Problem

#: A staging folder untouched this long [s] is stale even if its process cannot be checked.
STALE_AFTER_S = 3600.0

LOCK_NAME = ".workbench.lock"

#: Lock file descriptors this process holds. A forked child (a local Dask worker) closes its copies
#: at once: it must neither keep a dead parent's lock alive nor release it for the parent.
_HELD: set[int] = set()


def _drop_held_in_child() -> None:
    for fd in _HELD:
        with contextlib.suppress(OSError):   # already closed in this child: then it holds nothing
            os.close(fd)
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_drop_held_in_child)


def host_tag() -> str:
    """Eight hex digits naming this host in folder names (a hash: host names may hold any character)."""
    return hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host (signal 0 checks without sending anything)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # exists, owned by someone else
        return True
    except OSError:
        return True
    return True


def _mode_for_outputs() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o777 & ~mask


def describe_holder(info: dict[str, Any]) -> str:
    """``pid 123 on host h since 2026-12-15 10:00:00 (workbench sweep ...)`` from a lock file's data.

    Examples
    --------
    >>> describe_holder({"pid": 7, "host": "lab", "started": "2026-12-15 10:00:00", "command": "workbench sweep x"})
    'pid 7 on host lab since 2026-12-15 10:00:00 (workbench sweep x)'
    >>> describe_holder({})
    'a process that has not written its name yet'
    """
    if not info.get("pid"):
        return "a process that has not written its name yet"
    text = f"pid {info['pid']} on host {info.get('host', '?')} since {info.get('started', '?')}"
    return text + (f" ({info['command']})" if info.get("command") else "")


def _read_info(fd: int) -> dict[str, Any]:
    os.lseek(fd, 0, os.SEEK_SET)
    raw = os.read(fd, 65536)
    try:
        info = json.loads(raw.decode("utf-8")) if raw.strip() else {}
    except (UnicodeDecodeError, ValueError):
        return {"pid": 0, "unreadable": True}
    return info if isinstance(info, dict) else {"pid": 0, "unreadable": True}


class FolderLock:
    """Exclusive lock of an output folder for one writer; see the module docstring.

    ``acquire()`` creates the folder if needed and returns a note when it took over a stale lock
    (else ``""``); a held lock raises :class:`~workbench.errors.InputError` located at ``source``.
    Use as a context manager; ``release()`` removes the lock file, and the folder too if this lock
    created it and nothing else was written into it.
    """

    def __init__(self, folder: str | Path, command: str = "", source: str = "argument --out"):
        self.folder, self.command, self.source = Path(folder), command, source
        self.path = self.folder / LOCK_NAME
        self.note = ""
        self._fd: int | None = None
        self._created = False

    def _refuse(self, info: dict[str, Any]) -> InputError:
        return InputError(Problem(self.source, "", f"'{self.folder}' is being written by another workbench process: "
                                  f"{describe_holder(info)}; wait until it finishes or choose another folder"))

    def acquire(self) -> str:
        """Take the lock (see the class docstring)."""
        self._created = not self.folder.exists()
        self.folder.mkdir(parents=True, exist_ok=True)
        for _ in range(5):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0), 0o644)
            try:
                if not self._lock(fd):
                    raise self._refuse(_read_info(fd))
                if os.fstat(fd).st_ino != os.stat(self.path).st_ino:   # a releasing holder unlinked it: retry
                    os.close(fd)
                    continue
            except FileNotFoundError:
                os.close(fd)
                continue
            except BaseException:
                os.close(fd)
                raise
            old = _read_info(fd)
            if old.get("pid") or old.get("unreadable"):
                self.note = (f"note: took over the lock of '{self.folder}' left by {describe_holder(old)}, "
                             "which is no longer running")
            info = {"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                    "started": datetime.datetime.now().isoformat(sep=" ", timespec="seconds")}
            os.ftruncate(fd, 0)
            os.lseek(fd, 0, os.SEEK_SET)
            os.write(fd, (json.dumps(info) + "\n").encode())
            os.fsync(fd)
            self._fd = fd
            _HELD.add(fd)
            return self.note
        raise self._refuse({})

    def _lock(self, fd: int) -> bool:
        """Try an exclusive lock on ``fd``: True if taken, False if another process holds it."""
        try:
            import fcntl
        except ImportError:   # not POSIX: the holder's pid on this host decides
            info = _read_info(fd)
            return not (info.get("pid") and info.get("host") == socket.gethostname() and pid_alive(int(info["pid"]))
                        and int(info["pid"]) != os.getpid())
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        except OSError as exc:
            if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL):
                raise
            info = _read_info(fd)   # a file system without locks: fall back to the pid check
            return not (info.get("pid") and info.get("host") == socket.gethostname() and pid_alive(int(info["pid"])))
        return True

    def release(self) -> None:
        """Give the lock up (the file is removed while still locked, so no one takes a dead inode)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            _HELD.discard(self._fd)
            os.close(self._fd)
            self._fd = None
        if self._created and self.folder.is_dir() and not any(self.folder.iterdir()):
            self.folder.rmdir()   # this lock made the folder and the run wrote nothing into it

    def __enter__(self) -> Self:
        self.acquire()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.release()


def staging(parent: str | Path, prefix: str) -> Path:
    """A new, empty staging folder ``<parent>/<prefix>tmp-<pid>-<host>-<random>`` with the
    permissions of an ordinary output folder (the umask's, not ``mkdtemp``'s 0700)."""
    parent = Path(parent)
    parent.mkdir(parents=True, exist_ok=True)
    path = Path(tempfile.mkdtemp(prefix=f"{prefix}tmp-{os.getpid()}-{host_tag()}-", dir=parent))
    os.chmod(path, _mode_for_outputs())
    return path


def _age_s(path: Path) -> float:
    """Seconds since anything directly in ``path`` (or the folder itself) was last changed."""
    newest = path.lstat().st_mtime
    try:
        with os.scandir(path) as entries:
            for e in entries:
                newest = max(newest, e.stat(follow_symlinks=False).st_mtime)
    except OSError:   # an entry vanished while looking: what was seen decides
        return time.time() - newest
    return time.time() - newest


def is_stale(path: Path, prefix: str, legacy: str = "") -> bool:
    """Whether ``path`` is a staging folder of ``prefix`` that no live process owns: named
    ``<prefix>tmp-<pid>-<host>-…`` with a dead pid on this host, or older than
    :data:`STALE_AFTER_S`; a name matching the regular expression ``legacy`` (after the prefix;
    folders of older versions, which name no process) only when old. Never a folder of another
    user, a link, or anything else."""
    name = path.name
    if not name.startswith(prefix) or path.is_symlink() or not path.is_dir():
        return False
    if hasattr(os, "getuid") and path.lstat().st_uid != os.getuid():
        return False
    m = re.fullmatch(r"tmp-(\d+)-([0-9a-f]{8})-[A-Za-z0-9_]+", name[len(prefix):])
    if m:
        if m.group(2) == host_tag() and int(m.group(1)) != os.getpid() and not pid_alive(int(m.group(1))):
            return True
        return _age_s(path) > STALE_AFTER_S
    if legacy and re.fullmatch(legacy, name[len(prefix):]):
        return _age_s(path) > STALE_AFTER_S
    return False


def clean_stale(parent: str | Path, prefix: str, legacy: str = "") -> list[Path]:
    """Remove the stale staging folders of ``prefix`` in ``parent`` (:func:`is_stale`); returns them."""
    parent = Path(parent)
    removed = []
    try:
        candidates = [parent / n for n in os.listdir(parent) if n.startswith(prefix)]
    except OSError:
        return []
    for path in candidates:
        try:
            if is_stale(path, prefix, legacy):
                shutil.rmtree(path)
                removed.append(path)
        except OSError:   # vanished meanwhile, or not ours to remove: left alone
            continue
    return removed


class PrivateFolder:
    """A folder under the system temp folder that only this user can enter (0700, unpredictable
    name ``workbench-files-tmp-<pid>-<host>-…``), created on first use and removed by ``close()``
    (also on an exception or Ctrl-C when used as a context manager). Stale ones of killed runs
    are removed when the next one is created."""

    PREFIX = "workbench-files-"

    def __init__(self) -> None:
        self._path: Path | None = None
        self._owner = os.getpid()

    @property
    def path(self) -> Path:
        if self._path is None:
            self._owner = os.getpid()
            base = Path(tempfile.gettempdir())
            clean_stale(base, self.PREFIX)
            self._path = Path(tempfile.mkdtemp(prefix=f"{self.PREFIX}tmp-{os.getpid()}-{host_tag()}-", dir=base))
        return self._path

    def write(self, name: str, data: bytes) -> Path:
        """Create ``name`` in the folder with ``data``; never opens an existing file or a link."""
        if "/" in name or os.sep in name or name.startswith("."):
            raise ValueError(f"not a plain file name: {name!r}")
        target = self.path / name
        fd = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        return target

    def close(self) -> None:
        """Remove the folder (only in the process that made it: a forked copy of this object leaves it)."""
        if self._path is not None and os.getpid() == self._owner:
            shutil.rmtree(self._path, ignore_errors=True)
        self._path = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close()

    def __del__(self) -> None:   # a forgotten folder still goes when the object does
        if self._path is not None and sys is not None:
            self.close()
