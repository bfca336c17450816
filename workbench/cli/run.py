"""``workbench run`` and ``workbench check``."""

from __future__ import annotations

from pathlib import Path

import click

from workbench.cli import cli

DEFAULT_CONTROLLERS = ("kanayama",)


@cli.command()
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option("--controller", "-c", "controllers", multiple=True, metavar="NAME",
              help="Controller to run (repeatable): kanayama, samson, fuzzy, mpc, mpc_qp. Default: kanayama.")
@click.option("--out", "-o", type=click.Path(path_type=Path), default=None,
              help="Output folder for steps.csv, runs.csv and manifest.json (default: runs/<scenario>).")
@click.option("--set", "sets", multiple=True, metavar="CONTROLLER.KEY=VALUE",
              help="Controller option, e.g. kanayama.kx=2 (repeatable).")
@click.option("--rulebase", type=click.Path(path_type=Path), default=None,
              help="Rule base of the fuzzy controller (default rulebases/paper.toml).")
@click.option("--engine", type=click.Choice(["fast", "skfuzzy"]), default=None,
              help="Fuzzy inference engine: the verified fast evaluator (default) or scikit-fuzzy itself.")
@click.option("--mpc", "mpc_settings", type=click.Path(path_type=Path), default=None,
              help="MPC settings TOML (default: the documented defaults).")
def run(scenario: Path, controllers: tuple[str, ...], out: Path | None, sets: tuple[str, ...],
        rulebase: Path | None, engine: str | None, mpc_settings: Path | None) -> None:
    """Simulate controllers on a SCENARIO file and write tidy CSVs."""
    from workbench.cli.options import parse_sets
    from workbench.runner import run_scenario

    names = list(dict.fromkeys(controllers or DEFAULT_CONTROLLERS))
    options = parse_sets(sets, names)
    for name in names:
        if name == "fuzzy":
            if rulebase is not None:
                options.setdefault(name, {})["rulebase"] = str(rulebase)
            if engine is not None:
                options.setdefault(name, {})["engine"] = engine
        if name.startswith("mpc") and mpc_settings is not None:
            options.setdefault(name, {})["settings"] = str(mpc_settings)
    out = out or Path("runs") / scenario.stem
    results = run_scenario(scenario, names, options, out, progress=lambda m: click.echo(m, err=True))
    for r in results:
        m = r.metrics
        click.echo(f"{r.controller:10s} {r.scenario}: total_error {m['total_error']:.3f} m, rms {m['rms_error']:.4f} m, "
                   f"settling {m['settling_time']:.1f} s, compute median {m['compute_time_median_s'] * 1e6:.1f} µs")
    click.echo(f"wrote {out / 'steps.csv'}, {out / 'runs.csv'}, {out / 'manifest.json'}")


@cli.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
def check(files: tuple[Path, ...]) -> None:
    """Validate scenario files, rule bases (.toml, .fis) and settings; every problem at once."""
    from workbench.check import check_files
    from workbench.errors import InputError

    checked, errors = check_files(list(files))
    for path, kind, warnings in checked:
        for w in warnings:
            click.echo(str(w), err=True)
        click.echo(f"ok: {path} ({kind}{', %d warning(s)' % len(warnings) if warnings else ''})")
    if errors:
        raise InputError(errors)
