"""What a batched controller kernel is, and how a controller class names its own.

A controller class that can be stepped over B runs at once says so in its own class body with
``batch_kernel = "module:Class"`` (the string keeps the controllers free of this package; a
subclass, such as a user's plug-in derived from a built-in law, does not inherit it, because its
``step`` may differ). The kernel class is built from the B runs' controllers (one object per run;
runs may share one) and steps them together:

``kernel.step(k, r, x, y, theta) -> (v, omega, diagnostics)``

with ``r`` the reference of every run at sample k (:class:`RefArrays`), the measured poses as
arrays (B,), and the diagnostics as name → array (B,) in the controller's ``diagnostic_names``.
A run whose law fails at this step (the fuzzy policy ``no_rule_fired = "error"``) is reported in
``kernel.failures`` (run index → the error the one-run loop raises); the loop stops that run.
A kernel's ``refuse(controllers)`` returns why these controllers cannot be batched ("" if they
can), e.g. the scikit-fuzzy engine.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Protocol, Sequence

import numpy as np

from workbench.errors import SimulationError


@dataclass(frozen=True)
class RefArrays:
    """The references of B runs at one sample k: each field an array (B,)."""

    k: int
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray


class Kernel(Protocol):
    """A batched controller law (see the module docstring)."""

    diagnostic_names: tuple[str, ...]
    failures: dict[int, SimulationError]

    def step(self, k: int, r: RefArrays, x: np.ndarray, y: np.ndarray,
             theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]: ...


def kernel_class(controller: Any) -> Any:
    """The kernel class the controller's own class names in ``batch_kernel``, or None."""
    target = vars(type(controller)).get("batch_kernel")
    if not isinstance(target, str):
        return None
    module, name = target.split(":")
    return getattr(importlib.import_module(module), name)


def why_not(controllers: Sequence[Any]) -> str:
    """Why these controllers (one per run) cannot share one kernel; "" when they can."""
    classes = {kernel_class(c) for c in controllers}
    if None in classes:
        names = sorted({type(c).__name__ for c in controllers if kernel_class(c) is None})
        return f"no batched kernel for {', '.join(names)}"
    if len(classes) > 1:
        return "different controller laws"
    cls = classes.pop()
    refuse = getattr(cls, "refuse", None)
    return str(refuse(controllers)) if refuse is not None else ""


def make_kernel(controllers: Sequence[Any]) -> Kernel:
    """The kernel of these controllers (check :func:`why_not` first)."""
    return kernel_class(controllers[0])(controllers)  # type: ignore[no-any-return]


def distinct(controllers: Sequence[Any]) -> list[tuple[Any, np.ndarray]]:
    """The distinct controller objects of a batch, each with the indices of its runs."""
    groups: dict[int, tuple[Any, list[int]]] = {}
    for i, c in enumerate(controllers):
        groups.setdefault(id(c), (c, []))[1].append(i)
    return [(c, np.array(idx)) for c, idx in groups.values()]


def per_run(controllers: Sequence[Any], get: Any) -> np.ndarray:
    """One float per run from its controller (a gain, say)."""
    return np.array([get(c) for c in controllers], dtype=float)
