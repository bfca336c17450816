"""What scoring one rubric item gives: its lines (one per scenario or evaluation point: measured
against required) and the item's result, and how values and bounds are written for a student."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class Line:
    """One scenario of one item: what was measured against what was required."""

    scenario: str           # what the student reads: the name, or "hidden scenario N"
    passed: bool
    measured: str = ""      # "" for hidden scenarios
    required: str = ""      # "" for hidden scenarios
    value: float = math.nan  # the measured number (written only to the teacher's file for hidden scenarios)
    name: str = ""           # the scenario's real name (teacher's file only)
    threshold: str = ""      # the requirement (teacher's file only)


@dataclass
class ItemResult:
    """One rubric item of one submission."""

    text: str
    points: float
    earned: float
    hint: str = ""
    lines: list[Line] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return self.earned > 0 or self.points == 0


def fmt(value: float, unit: str) -> str:
    """A measured value with its unit.

    Examples
    --------
    >>> fmt(0.0123456, "m"), fmt(float("nan"), "s")
    ('0.01235 m', 'not measurable')
    """
    if not math.isfinite(value):
        return "not measurable"
    unit = "" if unit in ("", "1") else f" {unit}"
    return f"{value:.4g}{unit}"


def bound_text(low: float | None, high: float | None, unit: str) -> str:
    """The threshold of a metric item.

    Examples
    --------
    >>> bound_text(None, 0.03, "m"), bound_text(1.0, 2.0, "s")
    ('≤ 0.03 m', 'between 1 s and 2 s')
    """
    if low is not None and high is not None:
        return f"between {fmt(low, unit)} and {fmt(high, unit)}"
    return f"≤ {fmt(high, unit)}" if high is not None else f"≥ {fmt(low, unit)}"  # type: ignore[arg-type]
