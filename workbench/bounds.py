"""Physically meaningful bounds of the numbers a user writes, as annotated types.

Every number of a scenario is held to a range that a wheeled robot in a lab, a field or a
simulation study can need, far from where floating point loses meaning: a value outside is a
located error at validation (``docs/limits.md`` lists every one), never a run that overflows,
divides by zero or silently misleads. The ranges are ours; they are wide on purpose.
"""

from __future__ import annotations

from typing import Annotated, Any, Callable

from pydantic import AfterValidator, Field

#: Largest |coordinate| of a position [m] (1000 km).
POSITION = 1e6
#: Largest |angle| [rad] (about 160 turns: headings are continuous, not wrapped).
ANGLE = 1e3
#: Largest |speed| of a reference [m/s].
SPEED = 100.0
#: Largest |frequency| of a trajectory [rad/s].
FREQUENCY = 100.0

#: A position coordinate [m].
Position = Annotated[float, Field(ge=-POSITION, le=POSITION)]
#: An angle [rad].
Angle = Annotated[float, Field(ge=-ANGLE, le=ANGLE)]
#: A signed speed [m/s].
Speed = Annotated[float, Field(ge=-SPEED, le=SPEED)]
#: A length on the scale of a trajectory (amplitude) [m]; signed, as in x = c + a·sin(ωt).
Length = Annotated[float, Field(ge=-POSITION, le=POSITION)]
#: A signed angular frequency [rad/s].
Frequency = Annotated[float, Field(ge=-FREQUENCY, le=FREQUENCY)]


def _at_least(low: float) -> Callable[[float], float]:
    def check(value: float) -> float:
        if value < low:
            raise ValueError(f"must be >= {low:g}, got {value:g}")
        return value

    return check


def positive(low: float, high: float) -> Any:
    """A positive quantity in [``low``, ``high``]: zero and negative values read "must be > 0",
    tiny ones "must be >= low" (the smallest value that still means something physically).

    Examples
    --------
    >>> from workbench.files import Definition, validate
    >>> class R(Definition):
    ...     r: positive(1e-3, 5.0) = 0.02
    >>> validate(R, {"r": 1e-9}, "a.toml")
    Traceback (most recent call last):
    ...
    workbench.errors.InputError: a.toml: r: must be >= 0.001, got 1e-09
    >>> validate(R, {"r": 0.0}, "a.toml")
    Traceback (most recent call last):
    ...
    workbench.errors.InputError: a.toml: r: must be > 0.0, got 0.0
    """
    return Annotated[float, Field(gt=0.0, le=high), AfterValidator(_at_least(low))]
