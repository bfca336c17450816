"""Automatic tuning of rule bases and controller gains (``workbench tune SPEC``).

- :mod:`workbench.tune.spec` — the tuning spec (``tuning/*.toml``), validated and located;
- :mod:`workbench.tune.space` — the search space: membership parameters kept in order by
  construction, rule weights, controller options;
- :mod:`workbench.tune.evaluate` — many parameter sets × many runs at once on the sweep engine;
- :mod:`workbench.tune.study` — the Optuna study (CMA-ES or TPE), resumable from SQLite;
- :mod:`workbench.tune.output` — the tuned files with provenance, the trials, the report.
"""
