"""Analyse a report's tidy CSVs with pandas: reproduce its metric table and its position-error figure.

Run after ``workbench report`` (or point it at any report folder)::

    python examples/analyse_report.py reports/paper [--out DIR]

It loads ``steps.csv`` and ``runs.csv`` with :func:`workbench.results.load`, groups by controller
and scenario, recomputes ``total_error`` from the steps (it must equal the report's value), prints
the table, and draws the position error of every controller on one plot per scenario.

Like every command of the workbench (``workbench.outputs``), it never writes into its input: its
own output, ``total_error.csv`` and beside it ``position_error.png``, goes into ``--out``, by
default ``runs/examples/analyse_report/`` under the current folder, and it prints where.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from workbench import results  # noqa: E402
from workbench.outputs import checked_out  # noqa: E402


def main(folder: Path, out: Path | None = None) -> int:
    steps, runs = results.load(folder)
    target = checked_out("example", "analyse_report", out)
    target.mkdir(parents=True, exist_ok=True)
    # one table of the report: total error per controller and scenario, recomputed from the steps
    table = (steps.groupby(["scenario", "controller"], observed=True)["range_error"]
             .agg(total_error="sum", max_error="max").reset_index())
    reported = runs.set_index(["scenario", "controller"])["total_error"]
    table["reported_total_error"] = [reported.loc[(s, c)] for s, c in zip(table["scenario"], table["controller"])]
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    results.write_csv(table, target / "total_error.csv")
    # one figure of the report: position error over time, all controllers on one plot
    scenarios = list(table["scenario"].astype(str).unique())
    fig, axes = plt.subplots(1, len(scenarios), figsize=(6 * len(scenarios), 3.5), squeeze=False)
    for ax, scenario in zip(axes[0], scenarios):
        for controller, run in steps[steps["scenario"] == scenario].groupby("controller", observed=True):
            ax.semilogy(run["t"], run["range_error"], label=str(controller))
        ax.set(title=scenario, xlabel="t [s]", ylabel="position error [m]")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(target / "position_error.png", dpi=150)
    print(f"wrote {target / 'total_error.csv'}, {target / 'position_error.png'}")
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", default="reports/paper", type=Path, help="report folder (default reports/paper)")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default runs/examples/analyse_report/)")
    args = parser.parse_args()
    sys.exit(main(args.folder, args.out))
