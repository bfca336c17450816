"""Report sections that come from other modules: fuzzy membership functions and control
surfaces (paper Figs. 5–8), and the stability analysis of the controllers."""

from __future__ import annotations

from pathlib import Path
from typing import Any

Section = tuple[str, str]


def fuzzy_sections(spec: Any, planned: list[Any], figdir: Path, wanted: list[str]) -> list[Section]:
    """Membership-function and control-surface figures of every rule base in the report."""
    return []


def stability_sections(spec: Any, planned: list[Any], figdir: Path, tabdir: Path) -> list[Section]:
    """Frozen-time closed-loop spectral radius along each scenario, per controller."""
    return []
