"""Files of ``workbench paper-setup``: every setup tried (``setups.csv``) and ``report.md`` with the
verdict first and the closest setups (see :mod:`workbench.tune.inverse`)."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Callable

from workbench.errors import InputError, Problem
from workbench.files import check_writable_dir, write_text_atomic
from workbench.manifest import library_versions
from workbench.tune.evaluate import Pool
from workbench.tune.inverse import SetupTrial, best_rows, search, table, verdict

ROOT = Path(__file__).resolve().parents[2]


def paper_setup_report(evaluations: int, seed: int, workers: int | None, out: Path | None,
                       progress: Callable[[int, float], None] | None = None) -> tuple[list[Path], str]:
    """Run the setup search on the shipped paper scenario and write its files; returns them and the verdict."""
    if evaluations < 1:
        raise InputError(Problem("argument --evaluations", "", f"must be >= 1, got {evaluations}"))
    if seed < 0:
        raise InputError(Problem("argument --seed", "", f"must be >= 0, got {seed}"))
    if workers is not None and workers < 1:
        raise InputError(Problem("argument --workers", "", f"must be >= 1, got {workers}"))
    folder = out or Path("runs") / "tune" / "paper_setup"
    check_writable_dir(folder)
    with Pool(workers) as pool:
        trials = search(ROOT / "scenarios" / "paper.toml", ROOT / "rulebases" / "paper.toml",
                        ROOT / "settings" / "mpc.toml", evaluations, seed, pool, progress=progress)
    return write_paper_setup(folder, trials, seed)


def write_paper_setup(folder: Path, trials: list[SetupTrial], seed: int) -> tuple[list[Path], str]:
    """Write ``setups.csv`` and ``report.md`` of a finished search into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    rows = table(trials)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text_atomic(folder / "setups.csv", buf.getvalue())
    text = verdict(trials)
    versions = library_versions()
    lines = ["# The paper's setup as an inverse problem", "", text, "",
             "Controllers fixed: rulebases/paper.toml (fast engine), settings/mpc.toml; scenario scenarios/paper.toml "
             "(30 s). Objective: max(|F − 27.02| / 27.02, |M − 37.50| / 37.50); Optuna TPE, seed "
             f"{seed}; {len(trials)} setups. Ts applies to both controllers' runs.", "",
             "## The closest setups", "",
             "| x0 | y0 | θ0 | Ts [s] | feedforward | error | fuzzy | MPC | miss |", "|---|---|---|---|---|---|---|---|---|"]
    for s in best_rows(trials):
        lines.append(f"| {s.pose[0]:.3f} | {s.pose[1]:.3f} | {s.pose[2]:.3f} | {s.ts:g} | {s.feedforward} | {s.definition} | "
                     f"{s.fuzzy:.3f} | {s.mpc:.3f} | {s.miss * 100:.1f} % |")
    lines += ["", f"Every setup: [setups.csv](setups.csv). Versions: numpy {versions.get('numpy')}, "
                  f"scikit-fuzzy {versions.get('scikit-fuzzy')}, control {versions.get('control')}.", ""]
    write_text_atomic(folder / "report.md", "\n".join(lines))
    return [folder / "setups.csv", folder / "report.md"], text
