"""Klančar–Škrjanc model-predictive tracking (paper section 5; REFERENCE.md).

- :mod:`workbench.mpc.settings` — the ``[mpc]`` settings file (definition, validation);
- :mod:`workbench.mpc.model` — the linearised tracking-error model as a python-control system,
  its discretisation with ``control.sample_system`` and the verified fast path used per step;
- :mod:`workbench.mpc.closed_form` — the stacked prediction and the closed-form optimum;
- :mod:`workbench.mpc.qp` — the constrained variant (actuator limits inside an OSQP problem).

python-control is imported only in this package and in :mod:`workbench.stability`.
"""
