"""Stability figures are drawn from the CSV alone; plot functions take ax and return handles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from workbench.controllers import ControllerContext, build
from workbench.report.stability_plots import plot_poles, plot_spectral_radius, read_table, stability_figure
from workbench.robot import RobotParams
from workbench.stability import analyse, write_csv
from workbench.trajectory import Line, PaperEq30, sample


def test_figure_from_csv(tmp_path: Path) -> None:
    """CSV → table round trip, then both panels and a PNG."""
    ref = sample(PaperEq30(name="paper_eq30"), 0.1, 101)
    ctl = build("mpc", ControllerContext(RobotParams(), 0.1, ref))
    table = analyse(ctl, ref, 0.1, 101)
    path = tmp_path / "s.csv"
    write_csv(table, path)
    back = read_table(path)
    for name, col in table.columns.items():
        assert np.array_equal(back[name], col.astype(back[name].dtype)), name
    fig = Figure()
    a1, a2 = fig.subplots(1, 2)
    assert plot_spectral_radius(a1, back) and plot_poles(a2, back)
    png = stability_figure(path, tmp_path / "s.png", "t")
    assert png.stat().st_size > 1000


def test_figure_marks_lost_controllability(tmp_path: Path) -> None:
    """A reference at rest is uncontrollable everywhere: the shading is drawn."""
    line = Line(name="line", speed=0.0)
    ref = sample(line, 0.1, 10)
    table = analyse(build("kanayama", ControllerContext(RobotParams(), 0.1, ref)), ref, 0.1, 10)
    write_csv(table, tmp_path / "s.csv")
    fig = Figure()
    handles = plot_spectral_radius(fig.subplots(), read_table(tmp_path / "s.csv"))
    assert any(h.get_label() == "not controllable" for h in handles if hasattr(h, "get_label"))
