"""``workbench bench``: run the benchmark suites, print a table, optionally write JSON."""

from __future__ import annotations

from pathlib import Path

import click

from workbench.cli.group import cli


@cli.command()
@click.option("--quick", is_flag=True, help="Fewer repeats and smaller problems (a smoke run).")
@click.option("--json", "json_path", type=click.Path(path_type=Path), default=None,
              help="Write {name: {value, unit, target, target_met, note}} to this file.")
@click.option("--only", multiple=True, metavar="SUITE", help="Run only these suites (repeatable).")
def bench(quick: bool, json_path: Path | None, only: tuple[str, ...]) -> None:
    """Measure the workbench's speed figures against their targets."""
    import json

    from rich.console import Console
    from rich.table import Table

    from workbench.bench import SUITES, run_suites
    from workbench.errors import InputError, Problem, unknown_name
    from workbench.files import write_text_atomic

    for name in only:
        if name not in SUITES:
            raise InputError(Problem("argument --only", "", unknown_name("suite", name, SUITES)))
    if json_path is not None:
        from workbench.files import check_writable_dir

        if json_path.is_dir():
            raise InputError(Problem("argument --json", "", f"'{json_path}' is a folder; give a file name"))
        check_writable_dir(json_path.parent, "argument --json")
    figures = run_suites(list(only) or None, quick, progress=lambda m: click.echo(m, err=True))
    table = Table(title="workbench bench" + (" (quick)" if quick else ""))
    for col in ("figure", "value", "unit", "target", "met", "note"):
        table.add_column(col)
    for f in figures:
        met = "–" if f.target_met is None else ("yes" if f.target_met else "NO")
        table.add_row(f.name, f"{f.value:.4g}", f.unit, f.target, met, f.note)
    Console().print(table)
    if json_path is not None:
        write_text_atomic(json_path, json.dumps({f.name: f.as_dict() for f in figures}, indent=2) + "\n")
        click.echo(f"wrote {json_path}")
