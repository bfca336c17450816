"""``workbench stability``: frozen-time closed-loop poles and controllability along a reference."""

from __future__ import annotations

from pathlib import Path

import click

from workbench.cli.group import cli
from workbench.cli.options import controller_options, gather_options, names_command


@cli.command(cls=names_command())
@click.argument("scenario", type=click.Path(path_type=Path))
@controller_options("mpc")
@click.option("--out", "-o", type=click.Path(path_type=Path), default=None,
              help="Output folder for stability_<controller>.csv, .png and .svg (default: runs/<scenario>/stability/ under the current folder).")
@click.option("--method", type=click.Choice(["euler", "zoh", "tustin"]), default="euler", show_default=True,
              help="Discretisation of the error model for controllers without their own (euler = Eq. 25).")
@click.option("--along-run", is_flag=True,
              help="Also linearise each law at the errors of its own simulated run (meaningful for laws, like the "
                   "paper's fuzzy one, that have no linearisation at zero error).")
def stability(scenario: Path, controllers: tuple[str, ...], out: Path | None, sets: tuple[str, ...],
              rulebase: Path | None, engine: str | None, mpc_settings: Path | None, method: str, along_run: bool) -> None:
    """Spectral radius of A(k) − B·K(k) and controllability of (A(k), B) at every step of SCENARIO."""
    import numpy as np

    from workbench.files import check_writable_dir, slug
    from workbench.outputs import checked_out
    from workbench.report.extras import NOT_A_VERDICT
    from workbench.report.stability_plots import stability_figure
    from workbench.stability import run_stability, write_csv

    names, options = gather_options(controllers, "mpc", sets, rulebase, engine, mpc_settings)
    out = check_writable_dir(checked_out("stability", scenario.stem, out))
    loaded, tables = run_stability(scenario, names, options, method)
    for table in tables:
        csv_path = out / f"stability_{slug(table.controller)}.csv"
        write_csv(table, csv_path)
        s = table.summary()
        rough = len(s["non_differentiable_steps"])
        png = stability_figure(csv_path, out / f"stability_{slug(table.controller)}.png",
                               f"{table.controller} on {loaded.name}: frozen-time closed loop ({table.meta['gain']})",
                               note=NOT_A_VERDICT.format(rough=rough, n=s["steps"]) if rough else "")
        unstable, lost = s["unstable_steps"], s["uncontrollable_steps"]
        click.echo(f"{table.controller:10s} {loaded.name}: max spectral radius {s['max_spectral_radius']:.4f}, "
                   f"{len(unstable)} step(s) with rho >= 1{_list(unstable)}, controllability lost at {len(lost)} step(s){_list(lost)}")
        if s["non_differentiable_steps"]:
            click.echo(f"{'':10s} the law is not differentiable at the reference at {len(s['non_differentiable_steps'])} step(s): "
                       "its linearisation, and so its poles there, are not meaningful")
        click.echo(f"wrote {csv_path}, {png}, {png.with_suffix('.svg')}")
    if along_run:
        from workbench.stability_run import run_along

        for table in run_along(loaded, names, options):
            csv_path = out / f"stability_run_{slug(table.controller)}.csv"
            write_csv(table, csv_path)
            png = stability_figure(csv_path, out / f"stability_run_{slug(table.controller)}.png",
                                   f"{table.controller} on {loaded.name}: closed loop linearised along its run")
            s = table.summary()
            click.echo(f"{table.controller:10s} {loaded.name} along its run: median spectral radius "
                       f"{float(np.median(table.columns['spectral_radius'])):.4f}, {len(s['unstable_steps'])} step(s) with rho >= 1"
                       f"{_list(s['unstable_steps'])}")
            click.echo(f"wrote {csv_path}, {png}, {png.with_suffix('.svg')}")


def _list(steps: list[int], n: int = 8) -> str:
    if not steps:
        return ""
    shown = ", ".join(str(s) for s in steps[:n])
    return f" (k = {shown}{', …' if len(steps) > n else ''})"
