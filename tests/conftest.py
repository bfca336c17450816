"""Shared fixtures: paths, a CLI runner that drives ``workbench`` as a user would."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def root() -> Path:
    return ROOT


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``python -m workbench ARGS`` in a subprocess, as a user would from a shell."""
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, env=env, timeout=600)


@pytest.fixture
def cli():
    return run_cli


def write_scenario(tmp: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp / name
    path.write_text(text, encoding="utf-8")
    return path


MINIMAL = """
[trajectory]
name = "line"
speed = 0.2
[simulation]
ts = 0.1
duration = 3.0
[initial]
pose = [0.0, 0.0, 0.0]
"""
