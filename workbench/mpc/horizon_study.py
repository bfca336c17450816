"""What the MPC's horizon h → ∞ converges to: total error against h for three readings of the
MPC, with the frozen-time LQR (:mod:`workbench.controllers.lqr`) as the limit line.

- ``A_r = 0, A frozen``: the MPC minimises Σ eᵀQe + uᵀRu over h steps of the model frozen at
  A(k): its first move converges to the infinite-horizon LQR gain of (A(k), B(k), Q, R), which
  is what ``lqr`` applies. The total errors converge to the LQR's.
- ``A_r = 0``: the same cost on the time-varying prediction A(k+i); the limit is close to, but
  not exactly, the frozen-time LQR.
- ``A_r = 0.65·I`` (the documented default): the MPC tracks the decaying reference error
  A_rⁱ e(k) rather than zero, so its limit is another law with another total error.

Run ``python -m workbench.mpc.horizon_study [OUT [SCENARIO...]]`` (``OUT --redraw`` redraws
the figure from the CSV) to write ``horizon.csv`` and
``horizon.png`` (default ``docs/studies/``, scenarios ``paper figure8`` of the shipped ones; see
``docs/studies/horizon.md``).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

#: The MPC variants: label → options of the ``mpc`` controller.
VARIANTS: dict[str, dict[str, Any]] = {
    "A_r = 0, A frozen": {"a_r": [[0.0, 0, 0], [0, 0.0, 0], [0, 0, 0.0]], "frozen_a": True},
    "A_r = 0": {"a_r": [[0.0, 0, 0], [0, 0.0, 0], [0, 0, 0.0]]},
    "A_r = 0.65 I (default)": {},
}
HORIZONS = (1, 2, 4, 8, 16, 32, 64, 128)


def study(scenario: Any, horizons: tuple[int, ...] = HORIZONS, progress: Any = None) -> tuple[list[dict[str, Any]], float]:
    """Rows ``{variant, h, total_error}`` for every variant and horizon, and the LQR's total error."""
    from workbench.api import scenario as load, simulate

    loaded = load(scenario)
    rows = []
    for label, options in VARIANTS.items():
        for h in horizons:
            if progress:
                progress(f"{loaded.name}: {label}, h = {h}")
            res = simulate(loaded, "mpc", horizon=h, **options)
            rows.append({"scenario": loaded.name, "variant": label, "h": h, "total_error": res.metrics["total_error"]})
    return rows, simulate(loaded, "lqr").metrics["total_error"]


def read_csv(path: Path) -> dict[str, tuple[list[dict[str, Any]], float]]:
    """The results of a written ``horizon.csv`` (for redrawing the figure without rerunning)."""
    import csv

    out: dict[str, tuple[list[dict[str, Any]], float]] = {}
    with open(path, encoding="utf-8", newline="") as fh:
        for row in csv.DictReader(fh):
            rows, lqr = out.get(row["scenario"], ([], float("nan")))
            if row["variant"] == "LQR":
                lqr = float(row["total_error"])
            else:
                rows.append({"scenario": row["scenario"], "variant": row["variant"], "h": int(row["h"]),
                             "total_error": float(row["total_error"])})
            out[row["scenario"]] = (rows, lqr)
    return out


def draw(out: Path, results: dict[str, tuple[list[dict[str, Any]], float]]) -> None:
    """Write ``horizon.png`` (atomically) from ``results``."""
    from workbench.report.result_plot import horizon_figure

    fig = horizon_figure(results, VARIANTS)
    tmp = out / ".horizon.png.tmp"
    fig.savefig(tmp, format="png", dpi=110)
    tmp.replace(out / "horizon.png")


def main(argv: list[str]) -> None:
    from workbench.defaults import shipped
    from workbench.files import write_text_atomic

    out = Path(argv[0]) if argv else Path("docs/studies")
    names = argv[1:] or ["paper", "figure8"]
    if names == ["--redraw"]:   # the figure again from the CSV already written
        draw(out, read_csv(out / "horizon.csv"))
        return
    out.mkdir(parents=True, exist_ok=True)
    results = {n: study(shipped(f"scenarios/{n}.toml"), progress=lambda m: print(m, file=sys.stderr))
               for n in names}
    import csv
    import io

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")   # variant labels hold commas: quoted
    writer.writerow(["scenario", "variant", "h", "total_error"])
    for name, (rows, lqr) in results.items():
        writer.writerows([r["scenario"], r["variant"], r["h"], f"{r['total_error']:.6f}"] for r in rows)
        writer.writerow([name, "LQR", "inf", f"{lqr:.6f}"])
    write_text_atomic(out / "horizon.csv", buf.getvalue())
    draw(out, results)
    print(out.resolve() / "horizon.csv")


if __name__ == "__main__":
    main(sys.argv[1:])
