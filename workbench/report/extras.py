"""Report sections that come from other modules: fuzzy membership functions and control
curves/surfaces (paper Figs. 5–8, from :mod:`workbench.fuzzy.inspection`), and the frozen-time
stability analysis of each controller along each scenario (from :mod:`workbench.stability`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

Section = tuple[str, str]


def fuzzy_sections(spec: Any, planned: list[Any], folder: Path, wanted: list[str], art: Any) -> list[Section]:
    """Membership-function and control-surface figures of every rule base in the report."""
    if "membership" not in wanted and "control_surfaces" not in wanted:
        return []
    from workbench.files import sha256_file
    from workbench.fuzzy.io import load
    from workbench.fuzzy.inspection import figure_data
    from workbench.report.fuzzy_plots import write_figures

    paths = list(dict.fromkeys(r.options["rulebase"] for r in planned if r.spec.type == "fuzzy" and "rulebase" in r.options))
    out: list[Section] = []
    for path in paths:
        rb = load(path)

        def draw() -> list[str]:
            data = figure_data(rb)
            if "membership" not in wanted:
                data.variables = []
            if "control_surfaces" not in wanted:
                data.curves, data.matrices = [], []
            data.firing = []
            pngs = write_figures(data, folder / "figures", svg=True)
            return [str(q.relative_to(folder)) for p in pngs for q in (p, p.with_suffix(".svg"))]

        files = art.make(f"fuzzy_{Path(path).stem}", art.key("fuzzy", sha256_file(path), sorted(wanted)), draw)
        lines = [f"Rule base `{Path(path).name}` ({rb.name}): {rb.description.strip()}",
                 "The paper's membership-function figures are not available: these shapes are ours (see the "
                 "comments in the rule-base file for the criteria that chose them)."]
        lines += [f"![{Path(f).stem}]({f})" for f in files if f.endswith(".png")]
        out.append((f"Fuzzy rule base `{Path(path).stem}`: membership functions and control curves", "\n\n".join(lines)))
    return out


def stability_sections(spec: Any, planned: list[Any], folder: Path, art: Any, steps: Any) -> list[Section]:
    """Spectral radius of the frozen-time closed loop A(k) − B·K(k) along each scenario."""
    import numpy as np

    from workbench.report.runs import build
    from workbench.report.stability_plots import read_table, stability_figure

    lines = ["Frozen-time closed loop A(k) − B·K(k) of the linearised error model (Eq. 25) at every step along "
             "the reference: the MPC's own gain, and for the other controllers a numerical linearisation of their law. "
             "Spectral radius ≥ 1 marks a step where the frozen loop is not contracting; shaded spans are where "
             "(A(k), B) loses controllability (v_r = ω_r = 0, e.g. at Eq. 30's cusps). A law that is not differentiable at "
             "zero error has no linearisation there: the paper's fuzzy law takes the heading error atan2(e2, e1), which "
             "jumps at e = 0, so its spectral radius at such steps is a finite-difference artefact, not a stability verdict."]
    rows = ["| scenario | controller | steps with ρ ≥ 1 | max ρ | steps not controllable | steps where the law is not differentiable |",
            "|---|---|---|---|---|---|"]
    seen: set[tuple[str, str]] = set()
    run_rows = ["| scenario | controller | median ρ along its run | steps with ρ ≥ 1 |", "|:---|:---|---:|---:|"]
    for r in planned:
        if r.spec.type in ("fuzzy",) and r.options.get("engine") == "skfuzzy":
            continue  # same law as the fast engine; analysed once
        key = (r.scenario.name, r.spec.type + str(sorted(r.options.items())))
        if key in seen:
            continue
        seen.add(key)
        sc = r.scenario.scenario
        name = f"stability_{r.label}_{r.scenario.name}"
        csv, png = f"tables/{name}.csv", f"figures/{name}.png"

        def draw(r: Any = r, sc: Any = sc, name: str = name, csv: str = csv, png: str = png) -> list[str]:
            from workbench.stability import analyse, write_csv   # python-control: only when drawing

            table = analyse(build(r, spec), r.scenario.reference(), sc.simulation.ts, sc.n_steps)
            write_csv(table, folder / csv)
            stability_figure(folder / csv, folder / png, f"{r.label} on {r.scenario.name}")
            return [csv, png]

        art.make(name, art.key("stability", r.key), draw)
        if r.spec.type == "fuzzy":
            run_name = f"stability_run_{r.label}_{r.scenario.name}"
            run_csv, run_png = f"tables/{run_name}.csv", f"figures/{run_name}.png"

            def draw_run(r: Any = r, sc: Any = sc, csv: str = run_csv, png: str = run_png) -> list[str]:
                from workbench.stability import write_csv
                from workbench.stability_run import analyse_run

                mine = steps[(steps["scenario"].astype(str) == r.scenario.name) & (steps["controller"].astype(str) == r.label)]
                table = analyse_run(build(r, spec), r.scenario.reference(), sc.simulation.ts, mine[["e1", "e2", "e3"]].to_numpy())
                write_csv(table, folder / csv)
                stability_figure(folder / csv, folder / png, f"{r.label} on {r.scenario.name}: linearised along its run")
                return [csv, png]

            art.make(run_name, art.key("stability_run", r.key), draw_run)
            along = read_table(folder / run_csv)
            lines.append(f"![{run_name}]({run_png})")
            run_rows.append(f"| {r.scenario.name} | {r.label} | {float(np.median(along['spectral_radius'])):.3g} | "
                            f"{int(np.sum(along['unstable']))} of {len(along['step'])} |")
        c = read_table(folder / csv)
        rows.append(f"| {r.scenario.name} | {r.label} | {int(np.sum(c['unstable']))} | {float(np.max(c['spectral_radius'])):.4g} | "
                    f"{int(np.sum(~np.asarray(c['controllable'], dtype=bool)))} | "
                    f"{int(np.sum(~np.asarray(c.get('differentiable', np.ones(1, bool)), dtype=bool)))} |")
        lines.append(f"![{name}]({png})")
    parts = [lines[0], "\n".join(rows)]
    if len(run_rows) > 2:
        parts += ["Because the fuzzy law has no linearisation at zero error, it is also linearised at the errors of its "
                  "own run: the Jacobian of the closed-loop error map e(k+1) = e + Ts·f(e, u(e)) at the recorded e(k) "
                  "(equal to A(k) − B·K(k) at e = 0). Limits are left out, as above.", "\n".join(run_rows)]
    return [("Stability along the reference", "\n\n".join([*parts, *lines[1:]]))]
