"""``workbench inspect``, ``workbench eval`` and ``workbench convert``: rule bases at the terminal."""

from __future__ import annotations

from pathlib import Path

import click

from workbench.cli import cli


@cli.command()
@click.argument("rulebase", type=click.Path(path_type=Path))
@click.option("--out", "-o", type=click.Path(path_type=Path), default=None,
              help="Folder for the figures: memberships, control curves/surfaces, rule matrices, firing view.")
@click.option("--at", "at", multiple=True, metavar="INPUT=VALUE",
              help="Input values of the rule-firing view (default: the middle of each universe).")
def inspect(rulebase: Path, out: Path | None, at: tuple[str, ...]) -> None:
    """Show a rule base's variables, terms and rules; with --out, draw its figures."""
    from rich.console import Console
    from rich.table import Table

    from workbench.files import check_writable_dir
    from workbench.fuzzy.checks import semantic_problems
    from workbench.fuzzy.definition import load
    from workbench.fuzzy.inspection import figure_data, parse_assignments, rule_rows, variable_rows

    rb = load(rulebase)
    values = None
    if at:
        values = parse_assignments(at, rb, "argument --at")
    if out is not None:
        check_writable_dir(out)
    console = Console()
    console.print(f"[bold]{rb.name}[/bold]: {rb.description}")
    inf = rb.inference
    console.print(f"Mamdani: and={inf.and_} or={inf.or_} implication={inf.implication} aggregation={inf.aggregation} "
                  f"defuzzification={inf.defuzzification} resolution={inf.resolution} no_rule_fired={inf.no_rule_fired}")
    t = Table(title="variables and terms")
    for col in ("kind", "variable", "binding", "universe", "term", "shape"):
        t.add_column(col)
    for row in variable_rows(rb):
        t.add_row(*row)
    console.print(t)
    r = Table(title="rules")
    for col in ("label", "if", "then", "weight"):
        r.add_column(col)
    for rrow in rule_rows(rb):
        r.add_row(*rrow)
    console.print(r)
    for p in semantic_problems(rb, str(rulebase)):
        click.echo(str(p), err=True)
    if out is not None:
        from workbench.report.fuzzy_plots import write_figures

        for path in write_figures(figure_data(rb, values), out):
            click.echo(f"wrote {path}")


@cli.command(name="eval")
@click.argument("rulebase", type=click.Path(path_type=Path))
@click.argument("values", nargs=-1, metavar="INPUT=VALUE...")
@click.option("--engine", type=click.Choice(["fast", "skfuzzy"]), default="fast", help="Inference engine.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.option("--explain", is_flag=True, help="Also print every rule's activation.")
def eval_(rulebase: Path, values: tuple[str, ...], engine: str, as_json: bool, explain: bool) -> None:
    """Crisp outputs of RULEBASE for the given input values, e.g. range_error=0.2 heading_error=-0.5."""
    import json

    from workbench.fuzzy.definition import load
    from workbench.fuzzy.inspection import evaluate_inputs, parse_assignments

    rb = load(rulebase)
    result = evaluate_inputs(rb, parse_assignments(values, rb), engine)
    if not explain:
        result.pop("activations")
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    for name in result["clipped"]:
        click.echo(f"warning: {name} = {result['inputs'][name]:g} is outside its universe and is clipped to it", err=True)
    for out, value in result["outputs"].items():
        unit = rb.outputs[out].unit
        click.echo(f"{out} = {value:.6g} {unit}".rstrip() if value is not None else f"{out}: no rule fired")
        if explain:
            for label, a in result["activations"][out].items():
                if a > 0:
                    click.echo(f"    {label:12s} {a:.4f}")


@cli.command()
@click.argument("src", metavar="IN", type=click.Path(path_type=Path))
@click.argument("dst", metavar="OUT", type=click.Path(path_type=Path))
@click.option("--force", is_flag=True, help="Replace OUT if it exists.")
def convert(src: Path, dst: Path, force: bool) -> None:
    """Convert a rule base between our TOML and MATLAB .fis (by file extension)."""
    from workbench.fuzzy.inspection import convert as run_convert

    rb = run_convert(src, dst, force)
    click.echo(f"wrote {dst} ({rb.name}: {len(rb.inputs)} inputs, {len(rb.outputs)} outputs, {len(rb.rules)} rules)")
