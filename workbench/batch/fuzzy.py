"""The fuzzy tracking controller over B runs (:class:`workbench.controllers.fuzzy.FuzzyController`).

Per step, as the one-run law: the tracking errors and the bound signals of every run, the count
of inputs outside their universes, the rule base evaluated at all B points at once (the fast
engine's tables by :class:`~workbench.batch.fuzzy_table.TableEvaluator`, the exact engine by its
own ``evaluate`` on arrays), then per output the no-rule-fired policy run by run (``hold`` keeps
each run's own last value; ``error`` stops that run with the single run's message) and the
command (the output itself or a correction of the feedforward). The scikit-fuzzy engine, other
engines and ``firing_diagnostics`` are not batched: those runs take the one-run loop.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from workbench.batch.fuzzy_table import TableEvaluator
from workbench.batch.kernel import RefArrays, distinct
from workbench.batch.plant import errors
from workbench.errors import SimulationError
from workbench.fuzzy.exact import ExactEngine
from workbench.fuzzy.fast import FastEngine


def _libm(f: Any, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``f`` (``math.atan2``, ``math.hypot``) elementwise: NumPy's ``arctan2`` and ``hypot`` can
    differ from libm's in the last bit, and the one-run law uses libm (a rule base can be a steep
    function of its inputs, and a wrong last bit would then grow)."""
    return np.array([f(p, q) for p, q in zip(a.tolist(), b.tolist())], dtype=float).reshape(a.shape)


def _evaluator(engine: Any) -> Any:
    return TableEvaluator(engine) if type(engine) is FastEngine else engine


class _Group:
    """The runs of one controller object: its engine, policy, outputs and the held values."""

    def __init__(self, ctl: Any, idx: np.ndarray):
        self.ctl, self.idx = ctl, idx
        self.evaluator = _evaluator(ctl.engine)
        self.held = {n: np.full(len(idx), d if d is not None else 0.0) for n, _, _, d in ctl.commands}


class FuzzyKernel:
    """Batched fuzzy controller; diagnostics ``no_rule_fired`` and ``inputs_clipped``."""

    diagnostic_names: tuple[str, ...] = ("no_rule_fired", "inputs_clipped")

    def __init__(self, controllers: Sequence[Any]):
        self.b = len(controllers)
        self.groups = [_Group(c, idx) for c, idx in distinct(controllers)]   # engines' tables as arrays once
        self.failures: dict[int, SimulationError] = {}

    @staticmethod
    def refuse(controllers: Sequence[Any]) -> str:
        """Why these fuzzy controllers cannot be batched ("" if they can)."""
        if any(c.firing for c in controllers):
            return "firing_diagnostics are recorded by the one-run loop"
        engines = sorted({c.engine.name for c in controllers if type(c.engine) not in (FastEngine, ExactEngine)})
        return f"the {', '.join(engines)} engine has no batched evaluation" if engines else ""

    def step(self, k: int, r: RefArrays, x: np.ndarray, y: np.ndarray,
             theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Commands (v [m/s], ω [rad/s]) of every run, and the diagnostics."""
        e1, e2, e3 = errors(r.x, r.y, r.theta, x, y, theta)
        signal = {"range_error": _libm(math.hypot, e1, e2), "heading_error": _libm(math.atan2, e2, e1),
                  "e1": e1, "e2": e2, "e3": e3, "v_ref": r.v, "omega_ref": r.omega}
        v, w = r.v * np.cos(e3), r.omega.copy()
        missing, clipped = np.zeros(self.b), np.zeros(self.b)
        for g in self.groups:
            values = {name: signal[sig][g.idx] for name, sig, _, _ in g.ctl.signals}
            clipped[g.idx] = sum(~((lo <= values[n]) & (values[n] <= hi)) for n, _, lo, hi in g.ctl.signals)
            out = g.evaluator.evaluate(values)
            command = {"v": v[g.idx], "omega": w[g.idx]}
            miss = np.zeros(len(g.idx))
            for name, cmd, mode, default in g.ctl.commands:
                yk = np.broadcast_to(np.asarray(out[name], dtype=float), g.idx.shape)
                nan = np.isnan(yk)
                miss += nan
                if g.ctl.policy == "error":
                    self._fail(g, name, nan, values, r)
                fill = g.held[name] if g.ctl.policy == "hold" else float(default if default is not None else 0.0)
                yk = np.where(nan, fill, yk)
                g.held[name] = yk
                command[cmd] = yk if mode == "command" else command[cmd] + yk
            v[g.idx], w[g.idx], missing[g.idx] = command["v"], command["omega"], miss
        return v, w, {"no_rule_fired": missing, "inputs_clipped": clipped}

    def _fail(self, g: _Group, name: str, nan: np.ndarray, values: dict[str, np.ndarray], r: RefArrays) -> None:
        for j in np.flatnonzero(nan):
            i = int(g.idx[j])
            if i not in self.failures:
                seen = {n: float(a[j]) for n, a in values.items()}
                self.failures[i] = SimulationError(f"no fuzzy rule fired for output '{name}' at t = {float(r.t[i]):g} s "
                                                   f"(inputs {seen}); policy no_rule_fired = 'error'")
