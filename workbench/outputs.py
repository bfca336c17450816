"""Where every command writes: one rule.

**A command writes only into its output folder: ``--out DIR`` when given, else a folder under
the current working directory named by the command and its input** (never beside an input
file, never inside the installed package):

==============================  ===============================================
command                         default output folder (under the current folder)
==============================  ===============================================
``workbench report [SPEC]``     ``reports/<spec name>/``
``workbench run SCENARIO``      ``runs/<scenario file stem>/``
``workbench stability SCEN.``   ``runs/<scenario file stem>/stability/``
``workbench sweep SPEC``        ``runs/sweeps/<sweep name>/``
``workbench grade EXERCISE``    ``runs/grade/<exercise name>/``
``examples/analyse_report.py``  ``runs/examples/analyse_report/``
``workbench inspect`` / ``diff``  nothing without ``--out`` (they print to the terminal)
==============================  ===============================================

Each command prints the absolute path of what it wrote on standard output when it is done
(progress goes to standard error). An output folder inside the installed ``workbench`` package
is refused with exit status 2, whether it is the default or given by ``--out``.
"""

from __future__ import annotations

from pathlib import Path

from workbench.errors import InputError, Problem

#: Command → default output folder, relative to the current working directory.
DEFAULTS: dict[str, tuple[str, ...]] = {
    "report": ("reports", "{name}"),
    "run": ("runs", "{name}"),
    "stability": ("runs", "{name}", "stability"),
    "sweep": ("runs", "sweeps", "{name}"),
    "grade": ("runs", "grade", "{name}"),
    "example": ("runs", "examples", "{name}"),
}


def package_dir() -> Path:
    """The folder of the installed ``workbench`` package."""
    return Path(__file__).resolve().parent


def default_out(command: str, name: str) -> Path:
    """The default output folder of ``command`` for an input named ``name`` (see the module
    docstring), as an absolute path under the current working directory. ``name`` is a user's
    name and is made safe here (:func:`workbench.files.slug`), so no name leads elsewhere.

    Examples
    --------
    >>> default_out("stability", "paper").relative_to(Path.cwd()).as_posix()
    'runs/paper/stability'
    """
    from workbench.files import slug

    return Path.cwd().joinpath(*(part.format(name=slug(name)) for part in DEFAULTS[command]))


def checked_out(command: str, name: str, out: str | Path | None, source: str = "argument --out") -> Path:
    """``out`` (or the default of ``command``) as an absolute path, refused if it lies inside the
    installed package."""
    path = Path(out).resolve() if out is not None else default_out(command, name)
    pkg = package_dir()
    if path == pkg or pkg in path.parents:
        where = source if out is not None else f"default output of `workbench {command}`"
        raise InputError(Problem(where, str(path), f"is inside the installed workbench package ({pkg}); "
                                 "outputs never go there: pass --out DIR or run from another folder"))
    return path
