"""``workbench report``: the paper reproduction (default) or any report spec."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from workbench.cli.group import cli

DEFAULT_SPEC = Path("reports") / "paper.toml"


@cli.command()
@click.argument("spec", required=False, type=click.Path(path_type=Path))
@click.option("--out", "-o", type=click.Path(path_type=Path), default=None,
              help="Output folder (default: reports/<spec name>/ under the current folder).")
@click.option("--watch", is_flag=True, help="Rebuild whenever a rule base, scenario, settings or the spec is saved "
              "(one warm process: only what an edit changed is recomputed).")
@click.option("--serve", is_flag=True, help="Also serve the report on http://127.0.0.1:PORT/; the open page reloads "
              "itself after each rebuild and shows input errors (implies --watch).")
@click.option("--port", type=click.IntRange(0, 65535), default=8017, show_default=True,
              help="Port of --serve (0: any free port).")
def report(spec: Path | None, out: Path | None, watch: bool, serve: bool, port: int) -> None:
    """Build a comparison report (default: reports/paper.toml, the paper's section 6)."""
    from workbench.report.build import build_report

    if spec is None:
        spec = _default_spec()
        click.echo(f"no SPEC given: building {spec}", err=True)
    if not (watch or serve):
        outcome = build_report(spec, out, progress=lambda m: click.echo(m, err=True))
        click.echo(f"report: {(outcome.out / 'report.html').resolve()} ({len(outcome.computed)} run(s) computed, "
                   f"{len(outcome.reused)} reused, {outcome.seconds:.1f} s)")
        return
    _live(spec, out, serve, port)


def _live(spec: Path, out: Path | None, serve: bool, port: int) -> None:
    """--watch / --serve: a warm builder, rebuilt on every save of an input file until Ctrl-C."""
    from watchfiles import watch as watch_files

    from workbench.errors import InputError
    from workbench.report.live import LiveReport, Published

    server: Any = None
    if serve:
        from workbench.report.server import LiveServer

        try:
            server = LiveServer(port).start()
        except OSError as exc:
            from workbench.errors import Problem

            raise InputError(Problem("argument --port", "", f"cannot listen on 127.0.0.1:{port}: {exc.strerror or exc}"))
        click.echo(f"serving {server.url} (Ctrl-C to stop)")

    def told(page: Published) -> None:
        if server is not None:
            server.publish(page)
        if page.kind == "report":
            click.echo(f"report: {page.seconds:.2f} s after the change ({page.cpu_s:.2f} s CPU)", err=True)
        elif page.kind == "preview":
            click.echo(f"preview: {page.seconds:.2f} s after the change ({page.cpu_s:.2f} s CPU; {len(page.pending)} part(s) "
                       "still computing)", err=True)
        if page.stages:
            click.echo("  stages: " + ", ".join(f"{n} {w:.2f} s ({c:.2f} CPU)" for n, w, c in page.stages
                                                if w >= 0.005 or c >= 0.005), err=True)

    live = LiveReport(spec, out, preview=serve, progress=lambda m: click.echo(m, err=True), publish=told)
    try:
        live.rebuild()
        while True:
            files = _inputs(spec)
            click.echo(f"watching {len(files)} file(s); Ctrl-C to stop", err=True)
            for changes in watch_files(*{f.parent for f in files}, debounce=100, step=20,
                                       watch_filter=lambda _c, p: Path(p).resolve() in files):
                seen = _latency(changes)
                if seen is not None:
                    click.echo(f"change seen {1000 * seen:.0f} ms after the save", err=True)
                live.rebuild()
                if _inputs(spec) != files:
                    break      # the spec now names other files: watch those
    finally:
        live.settle()      # a report still being finished on disk is stopped: the last complete one stays
        if server is not None:
            server.close()


def _latency(changes: Any) -> float | None:
    """Seconds from the last save among ``changes`` (watchfiles' (change, path) pairs; its file's
    modification time) to now: the file watcher's latency. None when no changed file is left."""
    import os
    import time

    times = []
    for _, path in changes:
        try:
            times.append(os.stat(path).st_mtime)
        except OSError:
            continue
    return max(0.0, time.time() - max(times)) if times else None


def _inputs(spec: Path) -> set[Path]:
    """The files a rebuild reads (the spec alone while it does not load)."""
    from workbench.errors import InputError
    from workbench.report.spec import load_spec

    try:
        return {p.resolve() for p in load_spec(spec).input_files()}
    except InputError:
        return {spec.resolve()}


def _default_spec() -> Path:
    """``reports/paper.toml`` of the current folder, else the one shipped with the package
    (:func:`workbench.defaults.find`)."""
    from workbench.defaults import find

    return find(DEFAULT_SPEC.as_posix())
