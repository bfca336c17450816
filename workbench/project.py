"""``workbench init DIR``: a starter project the user owns and edits.

A project is a folder holding copies of the shipped defaults (:mod:`workbench.defaults`):

==========================  ================================================================
``README.md``               what to edit first, and the commands that use each file
``scenarios/``              the paper's scenario (Eq. 30) and the figure-eight
``rulebases/``              the fuzzy rule bases (``paper.toml`` is the fuzzy controller's default)
``settings/mpc.toml``       the MPC settings (horizon, Q, R, A_r, feedforward)
``reports/paper.toml``      the paper reproduction report spec
``exercises/heading_five/`` one auto-graded fuzzy-design exercise (with its teacher files)
==========================  ================================================================

Run from inside the project, every command reads these files instead of the shipped ones
(``workbench report`` builds ``reports/paper.toml`` of the current folder, the fuzzy controller
reads ``rulebases/paper.toml``), so editing them changes what the commands do. The relative paths
between them (``../scenarios/paper.toml`` in the report spec) are those of the shipped layout.

The folder is written whole or not at all: the files go into a temporary folder beside ``DIR``
that is renamed to ``DIR`` at the end. A ``DIR`` that exists and is not empty is refused.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from workbench.defaults import files, shipped
from workbench.errors import InputError, Problem

#: What a project holds: (shipped folder, the files of it copied; None = all of them).
CONTENTS: tuple[tuple[str, tuple[str, ...] | None], ...] = (
    ("scenarios", None),
    ("rulebases", None),
    ("settings", ("mpc.toml",)),
    ("reports", ("paper.toml",)),
    ("exercises", ("heading_five",)),
)

#: The ``#:schema`` line rule files start with (an editor hint, see docs/rulebases.md): rewritten
#: to the installed schema so that editors keep validating the copies.
SCHEMA_HINT = "#:schema "

README = """\
# My WMR workbench project

Made by `workbench init` (workbench {version}). Every file here is yours to edit; run the
commands from this folder and they read these files instead of the ones shipped with the package.

## Edit first

1. `rulebases/paper.toml`: the fuzzy controller's rule base (membership functions and rules of
   the paper's section 4). Change a membership function, then rebuild the report:

       workbench report

   It builds `reports/paper.toml` (the paper reproduction: fuzzy against MPC and the Kanayama and
   Samson laws) and writes `reports/paper/report.html`; the command prints where.
2. `scenarios/paper.toml`: the reference trajectory (the paper's Eq. 30), the initial pose, the
   robot and the actuator limits. One run of one controller:

       workbench run scenarios/paper.toml --controller fuzzy mpc

3. `settings/mpc.toml`: the MPC's horizon, weights and reference dynamics
   (`workbench run scenarios/paper.toml -c mpc --mpc settings/mpc.toml`).
4. `reports/paper.toml`: which controllers and scenarios the report compares.

## Teaching

`exercises/heading_five/` is an auto-graded fuzzy-design exercise: hand out its `README.md` and
`starter.toml`; `exercise.toml` and `teacher/` stay with the teacher. Grade a submission with

    workbench grade exercises/heading_five/exercise.toml SUBMISSION.toml

`workbench check FILE` validates any of these files and says what is wrong, file and key.
"""


def init_project(target: str | Path, source: str = "argument DIR") -> list[Path]:
    """Write a starter project into ``target`` (see the module docstring); return the files
    written, relative to it. ``target`` must not exist or be an empty folder
    (:class:`~workbench.errors.InputError` otherwise, located in ``source``)."""
    from workbench._version import __version__

    dest = Path(target).expanduser().absolute()
    if dest.exists() and not dest.is_dir():
        raise InputError(Problem(source, str(target), "exists and is not a folder"))
    if dest.is_dir() and any(dest.iterdir()):
        raise InputError(Problem(source, str(target), "is not empty: a project is written only into a new or empty "
                                                      "folder, so that nothing of yours is overwritten"))
    if not dest.parent.is_dir():
        raise InputError(Problem(source, str(target), f"its parent folder {dest.parent} does not exist"))
    schema = Path(__file__).resolve().parent / "schemas" / "rulebase.schema.json"
    written: list[Path] = []
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", dir=dest.parent))
    try:
        for name, chosen in CONTENTS:
            for rel in files(name):
                if chosen is not None and rel.parts[0] not in chosen:
                    continue
                out = tmp / name / rel
                out.parent.mkdir(parents=True, exist_ok=True)
                text = shipped(f"{name}/{rel.as_posix()}").read_bytes()
                if rel.suffix == ".toml" and text.startswith(SCHEMA_HINT.encode()):
                    first, _, rest = text.partition(b"\n")
                    text = f"{SCHEMA_HINT}{schema.as_uri()}\n".encode() + rest
                out.write_bytes(text)
                written.append(out.relative_to(tmp))
        (tmp / "README.md").write_text(README.format(version=__version__), encoding="utf-8")
        written.append(Path("README.md"))
        if dest.is_dir():
            dest.rmdir()   # empty (checked above)
        tmp.rename(dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return sorted(written)
