"""``workbench tune`` as a library call: check, run the study, write its outputs.

Every input is checked before a worker starts or a file is written: the spec and everything it
names (:func:`workbench.tune.study.prepare`), the budget overrides and the storage file
(:func:`workbench.tune.study.open_storage`: an SQLite file of this spec's study, or new).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from workbench.errors import InputError, Problem
from workbench.files import check_writable_dir, slug
from workbench.tune.evaluate import Pool
from workbench.tune.output import write_outputs
from workbench.tune.study import Outcome, Progress, check_budget, open_storage, prepare, run_study


def default_out(name: str) -> Path:
    """Where a study writes by default: ``runs/tune/<name>``."""
    return Path("runs") / "tune" / slug(name)


def tune(spec: str | Path, out: str | Path | None = None, *, storage: str | Path | None = None,
         workers: int | None = None, scheduler: str | None = None, evaluations: int | None = None,
         seconds: float | None = None, fresh: bool = False, write: bool = True,
         progress: Callable[[Progress], None] | None = None) -> tuple[Outcome, list[Path]]:
    """Run (or continue) the study of ``spec`` into ``out`` (default ``runs/tune/<name>``); returns
    what it did and the files it wrote."""
    check_budget(evaluations, seconds)
    if workers is not None and workers < 1:
        raise InputError(Problem("argument --workers", "", f"must be >= 1, got {workers}"))
    setup = prepare(spec)
    folder = Path(out) if out is not None else default_out(setup.spec.spec.name)
    check_writable_dir(folder)
    open_storage(setup, folder, storage, fresh)
    with Pool(workers, scheduler) as pool:
        outcome = run_study(setup, folder, pool, storage=storage, evaluations=evaluations, seconds=seconds,
                            progress=progress)
        written = write_outputs(outcome, folder, pool) if write else []
    return outcome, written
