"""Infinite-horizon discrete LQR gains of the tracking-error model along a reference.

python-control's ``control.dlqr`` solves the discrete algebraic Riccati equation at each
frozen operating point; :func:`gain_schedule` adds what a schedule along a reference needs
(identical operating points solved once, samples with no stabilising solution held). Used by the
LQR baseline (:mod:`workbench.controllers.lqr`).
"""

from __future__ import annotations

import control
import numpy as np

from workbench.mpc.discrete import DISCRETISATIONS


def gain_schedule(v_r: np.ndarray, omega_r: np.ndarray, ts: float, q: np.ndarray, r: np.ndarray,
                  method: str = "euler") -> tuple[np.ndarray, np.ndarray]:
    """K(k) (n, 2, 3) from ``control.dlqr`` at each operating point, and which were held.

    Parameters
    ----------
    v_r, omega_r : numpy.ndarray
        Reference speed [m/s] and turn rate [rad/s] per sample, shape (n,).
    ts : float
        Sample time [s].
    q, r : numpy.ndarray
        Q (3, 3) PSD and R (2, 2) PD.
    method : str
        Discretisation (:data:`workbench.mpc.discrete.DISCRETISATIONS`).

    Returns
    -------
    gains : numpy.ndarray
        (n, 2, 3) [(m/s, rad/s) per (m, m, rad)]; u = −K e.
    held : numpy.ndarray
        (n,) bool: no stabilising solution at that sample, the gain is held from a neighbour.

    Examples
    --------
    >>> k, held = gain_schedule(np.array([0.0, 0.2]), np.array([0.0, 0.0]), 0.1,
    ...                         np.diag([1.0, 40.0, 0.1]), np.diag([1e-3, 1e-3]))
    >>> held.tolist(), bool(np.array_equal(k[0], k[1]))
    ([True, False], True)
    """
    a, b = DISCRETISATIONS[method](np.asarray(v_r, float).reshape(-1), np.asarray(omega_r, float).reshape(-1), ts)
    n = a.shape[0]
    gains = np.full((n, 2, 3), np.nan)
    held = np.zeros(n, dtype=bool)
    cache: dict[bytes, np.ndarray] = {}
    for k in range(n):
        key = a[k].tobytes() + b[k].tobytes()
        if key not in cache:
            try:
                cache[key] = np.asarray(control.dlqr(a[k], b[k], q, r)[0], dtype=float)
            except (np.linalg.LinAlgError, ValueError, control.ControlArgument):
                cache[key] = np.full((2, 3), np.nan)
        gains[k] = cache[key]
        held[k] = bool(np.isnan(gains[k]).any())
    valid = np.flatnonzero(~held)
    if valid.size == 0:
        raise ValueError("the error model is not stabilisable at any sample of the reference "
                         "(v_r = ω_r = 0 throughout: a reference at rest); LQR has no gain")
    last = gains[valid[0]]
    for k in range(n):
        if held[k]:
            gains[k] = last
        else:
            last = gains[k]
    return gains, held
