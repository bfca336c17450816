"""The ``workbench`` click group: every command module registers itself on :data:`cli`.

:class:`WorkbenchGroup` turns the workbench's own errors into located lines and exit status 2.
The group lives here, not in ``workbench/cli/__init__.py``, so that command modules import it
without importing the package that imports them (one-way imports).
"""

from __future__ import annotations

from typing import Any

import click

from workbench._version import __version__


#: Most problems printed for one command; the rest are counted (docs/limits.md).
MAX_PROBLEMS = 200


class WorkbenchGroup(click.Group):
    """A click group that turns the workbench's own errors into located lines and exit status 2."""

    def invoke(self, ctx: click.Context) -> Any:
        import warnings

        from workbench.errors import InputError, Problem, SimulationError

        default_show = warnings.showwarning

        def show(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
            # the workbench's own warnings (e.g. an old-form rule file) are one line for the user
            if category.__module__.startswith("workbench"):
                click.echo(f"note: {message}", err=True)
            else:
                default_show(message, category, *args, **kwargs)

        warnings.showwarning = show
        # the workbench's notes to the user (FutureWarning: an old file form) show once each even
        # when Python's warnings are silenced (PYTHONWARNINGS=ignore)
        warnings.filterwarnings("default", category=FutureWarning, module=r"workbench(\.|$)")
        try:
            return super().invoke(ctx)
        except InputError as exc:
            for problem in exc.problems[:MAX_PROBLEMS]:
                click.echo(f"error: {problem}" if problem.severity == "error" else str(problem), err=True)
            if len(exc.problems) > MAX_PROBLEMS:
                more = len(exc.problems) - MAX_PROBLEMS
                rest = Problem(exc.problems[0].source, "", f"… and {more} more problems (the first {MAX_PROBLEMS} are shown)")
                click.echo(f"error: {rest}", err=True)
            ctx.exit(2)
        except SimulationError as exc:
            click.echo(f"error: run failed: {exc}", err=True)
            ctx.exit(2)
        except OSError as exc:  # a file or folder the user named could not be read or written
            where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
            click.echo(f"error: {where}{exc.strerror or exc}", err=True)
            ctx.exit(2)
        except KeyboardInterrupt:
            click.echo("interrupted; outputs already written are complete, nothing is half-written", err=True)
            ctx.exit(130)


@click.group(cls=WorkbenchGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="workbench")
def cli() -> None:
    """Design, compare and teach trajectory-tracking controllers of differential-drive robots."""
