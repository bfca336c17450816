"""``workbench run`` and ``workbench check``."""

from __future__ import annotations

from pathlib import Path

import click

from workbench.cli.group import cli
from workbench.cli.options import controller_options, gather_options, names_command

DEFAULT_CONTROLLER = "kanayama"


@cli.command(cls=names_command())
@click.argument("scenario", type=click.Path(path_type=Path))
@controller_options(DEFAULT_CONTROLLER)
@click.option("--out", "-o", type=click.Path(path_type=Path), default=None,
              help="Output folder for steps.csv, runs.csv and manifest.json (default: runs/<scenario>/ under the current folder).")
def run(scenario: Path, controllers: tuple[str, ...], out: Path | None, sets: tuple[str, ...],
        rulebase: Path | None, engine: str | None, mpc_settings: Path | None) -> None:
    """Simulate controllers on a SCENARIO file and write tidy CSVs."""
    from workbench.outputs import checked_out
    from workbench.runner import run_scenario

    names, options = gather_options(controllers, DEFAULT_CONTROLLER, sets, rulebase, engine, mpc_settings)
    out = checked_out("run", scenario.stem, out)
    results = run_scenario(scenario, names, options, out, progress=lambda m: click.echo(m, err=True))
    for r in results:
        m = r.metrics
        click.echo(f"{r.controller:10s} {r.scenario}: total_error {m['total_error']:.3f} m, rms {m['rms_error']:.4f} m, "
                   f"settling {m['settling_time']:.1f} s, compute median {m['compute_time_median_s'] * 1e6:.1f} µs")
    click.echo(f"wrote {out / 'steps.csv'}, {out / 'runs.csv'}, {out / 'manifest.json'}")


@cli.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
def check(files: tuple[Path, ...]) -> None:
    """Validate any user file: scenario, rule base (.toml, .fis), MPC settings, report or sweep spec,
    exercise; every problem at once.

    The kind is a .fis extension, a top-level kind = "..." line, the file's top-level tables, or
    its folder (scenarios/, rulebases/, settings/, reports/, sweeps/, exercise.toml): docs/files.md.
    """
    from workbench.check import check_files
    from workbench.errors import InputError

    checked, errors = check_files(list(files))
    for path, kind, warnings in checked:
        for w in warnings:
            click.echo(str(w), err=True)
        click.echo(f"ok: {path} ({kind}{', %d warning(s)' % len(warnings) if warnings else ''})")
    if errors:
        raise InputError(errors)
