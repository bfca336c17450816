"""The paper's setup as an inverse problem: the first setup tried is the paper's own reading, and
its numbers are those of an ordinary workbench run of that setup (fuzzy, MPC with Eq. 19)."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from workbench.cli import cli
from workbench.runner import run_scenario
from workbench.tune.evaluate import Pool
from workbench.tune.inverse import PAPER, miss, search, verdict

ROOT = Path(__file__).resolve().parents[1]


def test_the_first_setup_is_the_papers_reading_and_matches_a_plain_run():
    with Pool(1) as pool:
        trials = search(ROOT / "scenarios" / "paper.toml", ROOT / "rulebases" / "paper.toml",
                        ROOT / "settings" / "mpc.toml", 2, 0, pool, batch=2)
    first = trials[0]
    assert (first.ts, first.feedforward, first.definition) == (0.1, "paper_eq19", "total_error")
    assert first.pose == pytest.approx([1.1, 0.8, 0.0])
    runs = run_scenario(ROOT / "scenarios" / "paper.toml", ["fuzzy", "mpc"],
                        {"fuzzy": {"engine": "fast"}, "mpc": {"settings": str(ROOT / "settings" / "mpc.toml"),
                                                              "feedforward": "paper_eq19"}})
    assert first.fuzzy == pytest.approx(runs[0].metrics["total_error"], rel=1e-12)
    assert first.mpc == pytest.approx(runs[1].metrics["total_error"], rel=1e-12)
    assert first.miss == pytest.approx(max(abs(first.fuzzy - PAPER[0]) / PAPER[0], abs(first.mpc - PAPER[1]) / PAPER[1]))
    assert len(trials) == 2 and "paper's own reading" in verdict(trials)


def test_miss_is_the_larger_relative_miss():
    assert miss(27.02 * 1.05, 37.50 * 0.9) == pytest.approx(0.1)
    assert miss(float("nan"), 37.5) == float("inf")


def test_bad_arguments_exit_2(tmp_path):
    result = CliRunner().invoke(cli, ["paper-setup", "-n", "0", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "argument --evaluations: must be >= 1" in result.output
