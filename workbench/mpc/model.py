"""The linearised tracking-error model as python-control systems (REFERENCE.md; paper Eqs. 23–25).

States e = (e1, e2, e3) (the paper's ε₁, ε₂, ε₃) [m, m, rad], inputs u = (u1, u2) [m/s, rad/s]
with v = v_ff − u1, ω = ω_ff − u2 (:mod:`workbench.mpc.feedforward`). Linearised about e = 0:

    ė = A_c e + B_c u,  A_c = [[0, ω_r, 0], [−ω_r, 0, v_r], [0, 0, 0]],  B_c = [[1, 0], [0, 0], [0, 1]].

python-control owns this model: :func:`continuous_model` is a ``control.StateSpace`` and
:func:`sampled_model` discretises it with ``control.sample_system``. The per-step path of the
controller uses :mod:`workbench.mpc.discrete` instead, which the tests prove equal to
:func:`python_control_matrices` to 1e-12.
"""

from __future__ import annotations

import control
import numpy as np

#: Our method names → ``control.sample_system`` method names.
SAMPLE_METHODS: dict[str, str] = {"euler": "euler", "zoh": "zoh", "tustin": "tustin"}

B_C = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])


def continuous_model(v_r: float, omega_r: float) -> control.StateSpace:
    """Continuous error model at the operating point (v_r [m/s], ω_r [rad/s]); outputs = states.

    Examples
    --------
    >>> continuous_model(0.2, 1.0).A.tolist()
    [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.2], [0.0, 0.0, 0.0]]
    """
    a = np.array([[0.0, omega_r, 0.0], [-omega_r, 0.0, v_r], [0.0, 0.0, 0.0]])
    return control.ss(a, B_C, np.eye(3), np.zeros((3, 2)),
                      inputs=["u1", "u2"], states=["e1", "e2", "e3"], outputs=["e1", "e2", "e3"])


def sampled_model(v_r: float, omega_r: float, ts: float, method: str = "euler") -> control.StateSpace:
    """The error model sampled at ``ts`` [s] by ``control.sample_system`` (``euler`` is Eq. 25).

    Examples
    --------
    >>> d = sampled_model(0.2, 1.0, 0.1)
    >>> d.dt, d.B.tolist()
    (0.1, [[0.1, 0.0], [0.0, 0.0], [0.0, 0.1]])
    """
    return control.sample_system(continuous_model(v_r, omega_r), ts, method=SAMPLE_METHODS[method])


def python_control_matrices(v_r: np.ndarray, omega_r: np.ndarray, ts: float, method: str = "euler") -> tuple[np.ndarray, np.ndarray]:
    """(A, B) stacked over operating points, each built by :func:`sampled_model` (slow reference path)."""
    systems = [sampled_model(float(v), float(w), ts, method) for v, w in zip(np.ravel(v_r), np.ravel(omega_r))]
    return np.array([s.A for s in systems]), np.array([s.B for s in systems])
