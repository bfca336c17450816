"""The fuzzy tracking controller (paper section 4): any fuzzy system, driven through its binding.

The rule base is a free-standing fuzzy system (:mod:`workbench.fuzzy`); its ``[binding]``
(:mod:`workbench.controllers.binding`) says which controller signal each input reads and which
command each output drives: the command itself (``mode = "command"``) or a correction added to
the feedforward (``mode = "correction"``: v = v_ref·cos e3 + Δv, ω = ω_ref + Δω). A command no
output drives is the feedforward alone. An unbound system is refused with a located message
saying what binding is missing.

Per step it records, as ``diag_*`` columns: ``no_rule_fired`` (how many outputs had no rule
firing; the policy then decides: error / hold the previous value / the output's default) and
``inputs_clipped`` (how many inputs were outside their universe and clipped to it, as
scikit-fuzzy does). With ``firing_diagnostics = true`` also, per output, the activation of the
strongest rule (``top_<output>``) and its number (``top_rule_<output>``, 1-based).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

from pydantic import Field

from workbench.controllers.base import ControllerContext
from workbench.controllers.binding import bind
from workbench.controllers.registry import ControllerType, FileOption
from workbench.errors import InputError, Problem, SimulationError
from workbench.files import Definition, sha256_file, sha256_text, validate
from workbench.robot import Pose
from workbench.tracking import tracking_error
from workbench.trajectory import RefPoint


class FuzzyOptions(Definition):
    """Options of the fuzzy controller (``--rulebase``, ``--engine``, ``--set fuzzy.KEY=VALUE``)."""

    rulebase: str | None = Field(None, description="rule file (.toml or .fis), or a rule base object in Python; "
                                                   "default rulebases/paper.toml")
    engine: Literal["fast", "exact", "skfuzzy"] = Field(
        "fast", description="lookup tables (fast), exact NumPy inference, or scikit-fuzzy itself")
    no_rule_fired: Literal["error", "hold", "default"] | None = Field(
        None, description="override the rule base's inference.no_rule_fired policy")
    firing_diagnostics: bool = Field(False, description="record the strongest rule of each output per step")
    candidate: bool = Field(False, description="a tuning candidate (workbench tune sets it for the runs of its objective, "
                                               "which are not published): its lookup tables are not kept in the disk cache "
                                               "and their error bounds not measured (no table_error_bound_* params)")


def default_rulebase() -> Path:
    """``rulebases/paper.toml`` in the working folder, else the one shipped with the package
    (:func:`workbench.defaults.find`)."""
    from workbench.defaults import find

    return find("rulebases/paper.toml")


def make_engine(rb: Any, engine: str, source: str, disk_cache: bool = True) -> Any:
    """The named inference engine for rule base ``rb`` (see :mod:`workbench.fuzzy.engines`; fast
    engines shared by content in this process and their tables kept on disk unless not ``disk_cache``)."""
    from workbench.fuzzy.engines import make_engine as make

    return make(rb, engine, source, disk_cache)


class FuzzyController:
    """Mamdani fuzzy tracking law; see the module docstring."""

    name = "fuzzy"
    batch_kernel = "workbench.batch.fuzzy:FuzzyKernel"   # B runs at once (workbench.batch; fast and exact engines)

    def __init__(self, rb: Any, engine: Any, policy: str, path: Path | None, firing: bool = False, binding: Any = None,
                 bounds: bool = True):
        """``path`` is the file ``rb`` was read from, or None for a rule base made in Python (its
        hash is then the hash of its TOML text). ``bounds``: record the engine's table error bounds
        as params ``table_error_bound_<output>`` (reading them measures them)."""
        self.rulebase, self.engine, self.policy, self.firing = rb, engine, policy, firing
        where = str(path) if path is not None else f"rule base '{rb.name}' (in memory)"
        binding = binding if binding is not None else bind(rb, where, policy)
        self._inputs = [(n, binding.inputs[n], d.universe[0], d.universe[1]) for n, d in rb.inputs.items()]
        self._outputs = [(n, binding.outputs[n].command, binding.outputs[n].mode, binding.outputs[n].default)
                         for n in rb.outputs]
        names = ["no_rule_fired", "inputs_clipped"]
        if firing:
            for n in rb.outputs:
                names += [f"top_{n}", f"top_rule_{n}"]
        self.diagnostic_names: tuple[str, ...] = tuple(names)
        self.diagnostics: dict[str, float] = {}
        self.params: dict[str, Any] = {"rulebase": where, "rulebase_sha256": sha256_file(path) if path is not None
                                       else sha256_text(_toml(rb)), "engine": engine.name, "no_rule_fired": policy}
        for out, bound in (getattr(engine, "error_bounds", {}) if bounds else {}).items():
            self.params[f"table_error_bound_{out}"] = bound
        self._rule_no = {rb.label(i): i + 1 for i in range(len(rb.rules))}
        self.reset()

    @property
    def signals(self) -> tuple[tuple[str, str, float, float], ...]:
        """Per input: (input name, the controller signal it reads, universe low, high)."""
        return tuple(self._inputs)

    @property
    def commands(self) -> tuple[tuple[str, str, str, float | None], ...]:
        """Per output: (output name, the command it drives, mode, default)."""
        return tuple(self._outputs)

    @property
    def memory_names(self) -> tuple[str, ...]:
        """What the law remembers between samples: each output's last value (policy ``hold``)."""
        return tuple(f"held_{n}" for n, _, _, _ in self._outputs)

    def memory(self) -> tuple[float, ...]:
        """The held output values, in :attr:`memory_names` order."""
        return tuple(self._held[n] for n, _, _, _ in self._outputs)

    def set_memory(self, values: tuple[float, ...]) -> None:
        """Restore the held output values (as :meth:`memory` returned them)."""
        self._held = {n: float(v) for (n, _, _, _), v in zip(self._outputs, values)}

    def reset(self) -> None:
        """Forget the held outputs (they restart at each output's default, else 0)."""
        self._held = {n: (d if d is not None else 0.0) for n, _, _, d in self._outputs}
        self.diagnostics = {}

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]:
        """Command (v [m/s], ω [rad/s]) from the rule base."""
        te = tracking_error(state.x, state.y, state.theta, reference.x, reference.y, reference.theta)
        signal = {"range_error": te.range_error, "heading_error": te.heading_error, "e1": te.e1, "e2": te.e2,
                  "e3": te.e3, "v_ref": reference.v, "omega_ref": reference.omega}
        values, clipped = {}, 0
        for name, sig, lo, hi in self._inputs:
            x = signal[sig]
            clipped += not (lo <= x <= hi)
            values[name] = x
        out = self.engine.evaluate(values)
        missing = 0
        command = {"v": reference.v * math.cos(te.e3), "omega": reference.omega}
        for name, cmd, mode, default in self._outputs:
            y = out[name]
            if y != y:
                missing += 1
                if self.policy == "error":
                    raise SimulationError(f"no fuzzy rule fired for output '{name}' at t = {t:g} s "
                                          f"(inputs {values}); policy no_rule_fired = 'error'")
                y = self._held[name] if self.policy == "hold" else float(default if default is not None else 0.0)
            self._held[name] = y
            command[cmd] = y if mode == "command" else command[cmd] + y
        self.diagnostics = {"no_rule_fired": float(missing), "inputs_clipped": float(clipped)}
        if self.firing:
            for name, (_, acts) in self.engine.explain(values).items():
                label = max(acts, key=lambda k: acts[k]) if acts else ""
                self.diagnostics[f"top_{name}"] = acts[label] if label else math.nan
                self.diagnostics[f"top_rule_{name}"] = float(self._rule_no[label]) if label else math.nan
        return command["v"], command["omega"]


def _toml(rb: Any) -> str:
    from workbench.fuzzy.io import dumps

    return dumps(rb)


def make_fuzzy(ctx: ControllerContext) -> FuzzyController:
    """Factory: load, check, bind and build the rule base named in ``ctx.options`` (once per run).

    ``rulebase`` is a path (``str`` or :class:`~pathlib.Path`) or a rule base object
    (:class:`workbench.fuzzy.RuleBase`, e.g. from :func:`workbench.fuzzy.load` or
    :func:`workbench.fuzzy.loads`, or edited with ``model_copy``)."""
    from workbench.fuzzy.definition import RuleBase
    from workbench.fuzzy.io import load

    options = dict(ctx.options)
    given = options.get("rulebase")
    rb: Any = None
    if isinstance(given, RuleBase):
        rb = options.pop("rulebase")
    elif isinstance(given, Path):
        options["rulebase"] = str(given)
    elif given is not None and not isinstance(given, str):
        raise InputError(Problem(ctx.source, "fuzzy.rulebase", f"must be a path or a rule base, got {type(given).__name__}"))
    opts = validate(FuzzyOptions, options, ctx.source)
    path: Path | None = None
    if rb is None:
        path = Path(opts.rulebase) if opts.rulebase is not None else default_rulebase()
        rb = load(path)
    where = str(path) if path is not None else f"rule base '{rb.name}' (in memory)"
    policy = opts.no_rule_fired
    binding = bind(rb, where, policy)
    policy = policy or binding.no_rule_fired
    engine = make_engine(rb, opts.engine, where, disk_cache=not opts.candidate)
    return FuzzyController(rb, engine, policy, path, opts.firing_diagnostics, binding, bounds=not opts.candidate)


FUZZY = ControllerType("fuzzy", make_fuzzy, FuzzyOptions, files={"rulebase": FileOption("rulebase", default_rulebase)},
                       engine="engine", summary="fuzzy tracking law of any bound fuzzy system (paper section 4)")
