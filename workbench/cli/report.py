"""``workbench report``: the paper reproduction (default) or any report spec."""

from __future__ import annotations

from pathlib import Path

import click

from workbench.cli.group import cli

DEFAULT_SPEC = Path("reports") / "paper.toml"


@cli.command()
@click.argument("spec", required=False, type=click.Path(path_type=Path))
@click.option("--out", "-o", type=click.Path(path_type=Path), default=None,
              help="Output folder (default: reports/<spec name>/ under the current folder).")
@click.option("--watch", is_flag=True, help="Rebuild whenever a rule base, scenario, settings or the spec is saved.")
def report(spec: Path | None, out: Path | None, watch: bool) -> None:
    """Build a comparison report (default: reports/paper.toml, the paper's section 6)."""
    from workbench.errors import InputError, SimulationError
    from workbench.report.build import build_report
    from workbench.report.spec import load_spec

    if spec is None:
        spec = _default_spec()
        click.echo(f"no SPEC given: building {spec}", err=True)

    def once() -> None:
        outcome = build_report(spec, out, progress=lambda m: click.echo(m, err=True))
        click.echo(f"report: {(outcome.out / 'report.html').resolve()} ({len(outcome.computed)} run(s) computed, "
                   f"{len(outcome.reused)} reused, {outcome.seconds:.1f} s)")

    once()
    if not watch:
        return
    from watchfiles import watch as watch_files

    files = load_spec(spec).input_files()
    click.echo(f"watching {len(files)} file(s); Ctrl-C to stop", err=True)
    for _changes in watch_files(*{f.parent for f in files}, watch_filter=lambda _c, p: Path(p).resolve() in set(files)):
        try:
            once()
        except InputError as exc:  # keep watching: the user is editing
            for problem in exc.problems:
                click.echo(f"error: {problem}", err=True)
        except SimulationError as exc:
            click.echo(f"error: run failed: {exc}", err=True)
        files = load_spec(spec).input_files()


def _default_spec() -> Path:
    """``reports/paper.toml`` of the current folder, else the one shipped with the package
    (:func:`workbench.defaults.find`)."""
    from workbench.defaults import find

    return find(DEFAULT_SPEC.as_posix())
