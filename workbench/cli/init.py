"""``workbench init DIR``: write a starter project (:mod:`workbench.project`)."""

from __future__ import annotations

from pathlib import Path

import click

from workbench.cli.group import cli


@cli.command()
@click.argument("directory", metavar="DIR", type=click.Path(path_type=Path))
def init(directory: Path) -> None:
    """Write a starter project into DIR (new or empty): scenarios, rule bases, MPC settings,
    the paper report spec, one exercise and a README saying what to edit first."""
    from workbench.project import init_project

    written = init_project(directory)
    click.echo(f"wrote {len(written)} files; start with {directory / 'README.md'}", err=True)
    click.echo(str(directory.resolve()))
