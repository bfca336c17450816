"""``workbench animate``: a run folder's runs as a GIF or MP4 for slides."""

from __future__ import annotations

from pathlib import Path

import click

from workbench.cli.group import cli


@cli.command()
@click.argument("run_dir", type=click.Path(path_type=Path))
@click.option("--controller", "-c", "controllers", multiple=True, metavar="LABEL",
              help="Controller(s) to show, by their label in steps.csv (repeatable; default: all).")
@click.option("--scenario", default=None, help="Scenario of a report folder (default: its first).")
@click.option("--out", "-o", type=click.Path(path_type=Path), required=True, help="FILE.gif or FILE.mp4 to write.")
@click.option("--fps", type=float, default=20.0, show_default=True, help="Frames per second of the movie.")
@click.option("--speed", type=float, default=1.0, show_default=True, help="Simulated seconds per second of movie.")
def animate(run_dir: Path, controllers: tuple[str, ...], scenario: str | None, out: Path, fps: float, speed: float) -> None:
    """Animate the runs in RUN_DIR (a `workbench run` or `workbench report` folder) as the report's player does."""
    from workbench.report.animate import animate as write

    path = write(run_dir, out, controllers, scenario, fps, speed, progress=lambda m: click.echo(m, err=True))
    click.echo(f"wrote {path.resolve()}")
