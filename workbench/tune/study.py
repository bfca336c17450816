"""Run a tuning study: check everything, then ask Optuna for batches of trials, evaluate each
batch on the sweep engine, and tell the objective back; resumable from Optuna's SQLite storage.

Order of work: read the spec (every problem located), read the controller's files and build the
search space (terms that do not exist, bounds that break the order), make the training and
held-out runs, build the untuned controller once on the first run (options it refuses), check
the storage file (an Optuna study of this spec, or new) — all before any simulation runs. Then
the untuned objective is evaluated once (kept in the study), the original point is the first
trial where it lies inside the space, and batches of ``optimiser.batch`` trials run until the
study holds ``budget.evaluations`` finished trials or ``budget.seconds`` have passed.

Why Optuna's samplers: CMA-ES (through the ``cmaes`` package, Optuna's ``CmaEsSampler``) is the
standard derivative-free method for a few to a few dozen continuous parameters with a noisy,
non-separable objective, and it evaluates a population at a time, which is what a cluster wants;
TPE handles integers (the MPC horizon) and conditional spaces better and is the better choice
below ~10 parameters with a very small budget. Both are seeded, so a study is reproducible, and
both restore their state from the storage, so a resumed study continues where it stopped.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from workbench.controllers import ControllerContext, factory
from workbench.errors import InputError, Problem
from workbench.files import parse_toml, sha256_text
from workbench.scenario import Scenario
from workbench.sweep.files import RunFiles, base_files, rulebase_variant
from workbench.tune.evaluate import Candidate, Case, Pool, aggregate, evaluate, make_cases, scores
from workbench.tune.space import Space, make_space
from workbench.tune.spec import LoadedTuneSpec, read_spec

SQLITE_MAGIC = b"SQLite format 3\x00"


@dataclass
class Setup:
    """A checked study: the spec, its space, its runs and the untuned controller's files."""

    spec: LoadedTuneSpec
    space: Space
    files: dict[str, str]
    training: list[Case]
    heldout: list[Case]
    key: str

    @property
    def metrics(self) -> list[str]:
        return list(self.spec.spec.objective.metrics)

    def candidate(self, point: dict[str, Any] | None) -> Candidate:
        """The controller of ``point`` (None: the untuned one); a rule base the point makes
        invalid raises :class:`InputError`."""
        if point is None:
            return Candidate(dict(self.space.base_options), dict(self.files))
        options, edits = self.space.decode(point)
        files = dict(self.files)
        if edits:
            files["rulebase"] = rulebase_variant(self.files["rulebase"], edits, str(self.spec.path))[0]
        return Candidate(options, files)


def prepare(spec_path: str | Path | LoadedTuneSpec) -> Setup:
    """Everything checked before a study runs (see the module docstring); raises one :class:`InputError`.
    ``spec_path`` is a spec file or an already read spec (the fair experiment composes its own)."""
    loaded = spec_path if isinstance(spec_path, LoadedTuneSpec) else read_spec(spec_path)
    s, source = loaded.spec, str(loaded.path)
    files = base_files(s.controller, s.options, loaded.path.parent, source)
    rulebase = parse_toml(files["rulebase"], "rulebase") if "rulebase" in files else None
    space = make_space(s, rulebase, source)
    training = make_cases(s.training, loaded.training_scenarios, s.seed, source, "training")
    held = s.heldout
    heldout = make_cases(held, loaded.heldout_scenarios(), s.seed + 1, source, "heldout") if held is not None else []
    if len(training) > 2000:
        raise InputError(Problem(source, "training", f"{len(training)} runs per evaluation; at most 2000"))
    sc = Scenario.model_validate(training[0].scenario)
    with RunFiles() as rf:
        try:
            factory(s.controller)(ControllerContext.for_scenario(sc, sc.reference(), rf.options(s.options, files),
                                                                 source=f"{source}: options"))
        except InputError as exc:
            raise InputError([Problem(source, "options", str(p)) for p in exc.problems]) from None
    what = s.model_dump(mode="json", exclude={"name", "description", "budget", "heldout"})
    key = sha256_text(json.dumps({"spec": what, "files": {k: sha256_text(v) for k, v in files.items()},
                                  "training": sha256_text(json.dumps([c.scenario for c in training], sort_keys=True))},
                                 sort_keys=True))
    return Setup(loaded, space, files, training, heldout, key)


def objective_of(setup: Setup, candidates: list[Candidate], cases: list[Case], pool: Pool) -> tuple[list[float], list[str], np.ndarray]:
    """Objective of each candidate on ``cases`` (NaN with the reason when a run failed), and the
    per-run scores."""
    obj = setup.spec.spec.objective
    ev = evaluate(setup.spec.spec.controller, candidates, cases, setup.metrics, pool)
    per_run = scores(ev, obj.metrics)
    values, reasons = [], []
    for i in range(len(candidates)):
        row = per_run[i]
        if ev.errors[i] or not np.isfinite(row).all():
            bad = int(np.flatnonzero(~np.isfinite(row))[0]) if not np.isfinite(row).all() else -1
            values.append(math.nan)
            reasons.append(ev.errors[i] or f"run {bad}: a metric of the objective is NaN (e.g. never settles)")
        else:
            values.append(aggregate(row, obj.aggregate, obj.quantile))
            reasons.append("")
    return values, reasons, per_run


#: trials asked and evaluated together per worker when the spec leaves ``optimiser.batch`` at 0: each
#: worker steps its candidates' runs in one lockstep batch (4 × 8 runs of the paper spec).
ROUND_PER_WORKER = 4


def _quick_commits(storage: Any) -> None:
    """SQLite in write-ahead-log mode with ``synchronous = NORMAL`` on the study's connections: a
    commit no longer waits for the disk (Optuna commits every suggested parameter, 30 per trial of
    the paper spec: 1.05 s per ask/tell of a 30-parameter CMA-ES trial, 0.42-0.78 s so, measured at
    load 13-15 on the shared 2-core machine). The file stays
    consistent if the process or the machine stops; only the last commits may be lost, which a
    resumed study treats as trials that did not finish."""
    from sqlalchemy import event

    def pragmas(connection: Any, record: Any) -> None:
        cursor = connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    event.listen(storage.engine, "connect", pragmas)
    storage.engine.dispose()      # the connection made while creating the tables takes them too


def _storage(path: Path, setup: Setup) -> Any:
    """The Optuna storage at ``path``, refused if it is not SQLite or holds another study."""
    import optuna

    source = str(path)
    if path.is_dir():
        raise InputError(Problem(source, "", "is a folder; --storage names the study's SQLite file"))
    if path.exists():
        with path.open("rb") as fh:
            head = fh.read(16)
        if path.stat().st_size and head != SQLITE_MAGIC:
            raise InputError(Problem(source, "", "not an SQLite file; give a new storage file or the one of this study"))
    url = f"sqlite:///{path.resolve()}"
    try:
        storage = optuna.storages.RDBStorage(url)
        _quick_commits(storage)
        names = optuna.get_all_study_names(storage)
    except Exception as exc:   # an SQLite file that is not Optuna's: one located line
        raise InputError(Problem(source, "", f"not an Optuna study storage ({type(exc).__name__}: "
                                             f"{str(exc).splitlines()[0][:200]})")) from None
    name = setup.spec.spec.name
    others = [n for n in names if n != name]
    if others:
        raise InputError(Problem(source, "", f"this storage belongs to another study ({', '.join(others)}), not "
                                             f"'{name}'; give another --storage or --out"))
    if name in names:
        study = optuna.load_study(study_name=name, storage=storage)
        if study.user_attrs.get("key") != setup.key:
            raise InputError(Problem(source, "", f"the study '{name}' stored here was made from a different spec, rule "
                                                 f"base or run set (key {str(study.user_attrs.get('key'))[:12]}, this spec "
                                                 f"{setup.key[:12]}); give another --storage or --out, or --fresh"))
    return storage


def _sampler(setup: Setup) -> Any:
    import optuna

    s = setup.spec.spec
    if s.optimiser.sampler == "tpe":
        return optuna.samplers.TPESampler(seed=s.seed, multivariate=True)
    # The original point is the first trial (enqueued), so the search starts from the untuned
    # controller; CMA-ES's own mean starts at the centre of the (normalised) space.
    return optuna.samplers.CmaEsSampler(seed=s.seed, warn_independent_sampling=False)


def _distributions(space: Space) -> dict[str, Any]:
    from optuna.distributions import FloatDistribution, IntDistribution

    return {d.name: IntDistribution(int(d.low), int(d.high), log=d.log) if d.integer else
            FloatDistribution(d.low, d.high, log=d.log) for d in space.dimensions}


@dataclass
class Progress:
    """Where a study is after a batch: finished trials, the budget, the best objective so far."""

    done: int
    total: int
    best: float
    baseline: float
    elapsed_s: float


@dataclass
class Outcome:
    """What :func:`run_study` did."""

    setup: Setup
    study: Any
    baseline: float
    best: float
    best_point: dict[str, Any] | None
    trials_run: int
    wall_s: float
    mode: str
    notes: list[str] = field(default_factory=list)


def run_study(setup: Setup, out: str | Path, pool: Pool, *, storage: str | Path | None = None,
              evaluations: int | None = None, seconds: float | None = None, fresh: bool = False,
              progress: Callable[[Progress], None] | None = None) -> Outcome:
    """Run (or continue) the study of a prepared ``setup`` on ``pool``; see the module docstring.
    ``evaluations`` and ``seconds`` override the spec's budget; ``fresh`` deletes this spec's
    stored study first. The storage is checked before anything runs."""
    import optuna
    from optuna.trial import TrialState

    s = setup.spec.spec
    store = open_storage(setup, out, storage, fresh)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name=s.name, storage=store, direction="minimize", sampler=_sampler(setup),
                                load_if_exists=True)
    notes: list[str] = []
    for stale in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        # a call that was stopped mid-batch: those trials did not finish
        study.tell(stale.number, state=TrialState.FAIL)
        notes.append(f"trial {stale.number} was interrupted by an earlier call; marked failed")
    if not study.user_attrs:
        study.set_user_attr("key", setup.key)
        study.set_user_attr("spec", str(setup.spec.path))
        study.set_user_attr("spec_sha256", setup.spec.sha256)
        original = setup.space.original()
        if original is not None:
            study.enqueue_trial(original)
    budget = evaluations or s.budget.evaluations
    limit = s.budget.seconds if seconds is None else seconds
    dists = _distributions(setup.space)
    t0 = time.perf_counter()
    run = 0
    if "baseline" not in study.user_attrs:
        values, reasons, _ = objective_of(setup, [setup.candidate(None)], setup.training, pool)
        study.set_user_attr("baseline", values[0] if math.isfinite(values[0]) else None)
        study.set_user_attr("baseline_error", reasons[0])
    baseline = study.user_attrs["baseline"]
    baseline = math.nan if baseline is None else float(baseline)
    batch = s.optimiser.batch or ROUND_PER_WORKER * pool.workers
    while True:
        finished = sum(t.state in (TrialState.COMPLETE, TrialState.FAIL) for t in study.get_trials(deepcopy=False))
        left = budget - finished
        if left <= 0 or (limit and time.perf_counter() - t0 >= limit):
            break
        trials = [study.ask(dists) for _ in range(min(batch, left))]
        made: list[tuple[Any, Candidate | None, str]] = []
        for t in trials:
            try:
                made.append((t, setup.candidate(t.params), ""))
            except InputError as exc:   # cannot happen for membership parameters (in order by construction)
                made.append((t, None, " | ".join(str(p) for p in exc.problems)))
        good = [(t, c) for t, c, _ in made if c is not None]
        values, reasons, _ = objective_of(setup, [c for _, c in good], setup.training, pool) if good else ([], [], None)
        result = dict(zip([t.number for t, _ in good], zip(values, reasons)))
        for t, c, why in made:
            value, reason = result.get(t.number, (math.nan, why))
            if math.isfinite(value):
                study.tell(t, value)
            else:
                t.set_user_attr("error", reason[:500])
                study.tell(t, state=TrialState.FAIL)
        run += len(trials)
        if progress:
            progress(Progress(finished + len(trials), budget, _best(study), baseline, time.perf_counter() - t0))
    mode = pool.mode
    best_value = _best(study)
    best_point = study.best_trial.params if math.isfinite(best_value) else None
    return Outcome(setup, study, baseline, best_value, best_point, run, time.perf_counter() - t0, mode, notes)


def storage_path(out: str | Path, storage: str | Path | None) -> Path:
    """The storage file: ``--storage`` or ``<out>/study.db``."""
    return Path(storage) if storage is not None else Path(out) / "study.db"


def check_budget(evaluations: int | None, seconds: float | None) -> None:
    """The command-line budget overrides, refused when not a budget."""
    problems = []
    if evaluations is not None and evaluations < 1:
        problems.append(Problem("argument --evaluations", "", f"must be >= 1, got {evaluations}"))
    if seconds is not None and (not math.isfinite(seconds) or seconds < 0):
        problems.append(Problem("argument --seconds", "", f"must be a number >= 0, got {seconds}"))
    if problems:
        raise InputError(problems)


def open_storage(setup: Setup, out: str | Path, storage: str | Path | None, fresh: bool) -> Any:
    """The checked Optuna storage of ``setup`` (see :func:`_storage`); ``fresh`` deletes this
    spec's study in it first."""
    path = storage_path(out, storage)
    if path.is_dir():
        raise InputError(Problem(str(path), "", "is a folder; --storage names the study's SQLite file"))
    if fresh and path.exists():
        _storage_delete(path, setup.spec.spec.name)
    path.parent.mkdir(parents=True, exist_ok=True)
    return _storage(path, setup)


def _best(study: Any) -> float:
    from optuna.trial import TrialState

    done = [t.value for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
    return float(min(done)) if done else math.nan


def _storage_delete(path: Path, name: str) -> None:
    import optuna

    try:
        if name in optuna.get_all_study_names(f"sqlite:///{path.resolve()}"):
            optuna.delete_study(study_name=name, storage=f"sqlite:///{path.resolve()}")
    except Exception as exc:   # not a storage we can open: refused, nothing deleted
        raise InputError(Problem(str(path), "", f"not an Optuna study storage ({type(exc).__name__}); nothing deleted")) from None


def check_file(path: Path) -> list[Problem]:
    """``workbench check`` for tuning specs: the spec, the files and runs it names, its search
    space and the untuned controller, as :func:`prepare` checks them (nothing runs)."""
    prepare(path)
    return []
