"""Experiments at scale: sweep specs, their points, and their execution on Dask.

Pipeline (STYLE.md: definition → built → result → report):

- :mod:`workbench.sweep.spec` — the ``sweeps/*.toml`` definition and its validation (every
  problem located, all at once, before anything runs);
- :mod:`workbench.sweep.locations` — what an axis ``location`` names and how a value is applied
  to a scenario or a controller's options (always by building a new definition);
- :mod:`workbench.sweep.plan` — the size of a sweep (refused above ``MAX_RUNS`` before anything is
  built), the points made one at a time, and their deterministic run ids;
- :mod:`workbench.sweep.files` — the texts of files controllers read, written per chunk into a
  private folder and checked after reading;
- :mod:`workbench.sweep.worker` — what a Dask worker runs: a chunk of runs, each failure recorded;
- :mod:`workbench.sweep.store` — the output folder: read-only checks, repairs, appended CSVs or
  Parquet parts, resume;
- :mod:`workbench.sweep.scheduler` — connecting to ``--scheduler`` within a deadline whatever answers;
- :mod:`workbench.sweep.engine` — local cluster, existing scheduler or in-process execution, under
  the output folder's lock (:mod:`workbench.folders`);
- :mod:`workbench.sweep.report` — tables and figures of a finished sweep, from its CSVs only.

Dask is imported only in this package (and in :mod:`workbench.bench.sweep`).
"""
