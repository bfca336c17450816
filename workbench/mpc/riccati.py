"""Infinite-horizon discrete LQR gains of the tracking-error model along a reference.

The gain at each frozen operating point is python-control's ``control.dlqr``. A schedule needs
one per reference sample (301 for the paper's trajectory), and ``control.dlqr`` costs ~8 ms a call
(SciPy's generic QZ solver), so :func:`gain_schedule` first solves every sample's 3 × 3 discrete
algebraic Riccati equation at once with the structured doubling algorithm (:func:`doubling`; Chu,
Fan, Lin & Wang, "Structure-preserving algorithms for periodic discrete-time algebraic Riccati
equations", Int. J. Control 77, 2004; E. K.-W. Chu et al., Linear Algebra Appl. 396, 2005), which
converges quadratically for a stabilisable and detectable pair, and keeps a sample's doubling gain
only when it passes the checks of a stabilising solution: finite, the frozen closed loop
A − B K Schur stable, and the equation's residual below :data:`RESIDUAL` relative to X. Every other
sample goes to ``control.dlqr`` (identical operating points solved once); samples with no
stabilising solution there are held from a neighbour. Tests compare the doubling gains with
``control.dlqr`` at every sample of the shipped references. Used by the LQR baseline
(:mod:`workbench.controllers.lqr`).
"""

from __future__ import annotations

import control
import numpy as np

from workbench.mpc.discrete import DISCRETISATIONS

#: largest relative residual ‖X − (AᵀXA − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q)‖ / max(1, ‖X‖) of a kept
#: doubling solution (max-abs norms); converged solutions reach ~1e-14.
RESIDUAL = 1e-10
#: doubling steps: each squares the convergence factor, so 40 are far past any stabilisable sample
#: (a factor of 0.9999 per sample is 1e-15 after 19 steps); there is no early exit.
STEPS = 40


def _t(m: np.ndarray) -> np.ndarray:
    return np.swapaxes(m, -1, -2)


def doubling(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gains K (n, m, s), NaN where refused, and a mask of the samples kept, for the DARE
    X = AᵀXA − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q of every pair (a[k], b[k]) at once.

    The structured doubling iteration: A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q; with W = I + GₖHₖ,
    Aₖ₊₁ = Aₖ W⁻¹ Aₖ, Gₖ₊₁ = Gₖ + Aₖ W⁻¹ Gₖ Aₖᵀ, Hₖ₊₁ = Hₖ + Aₖᵀ Hₖ W⁻¹ Aₖ, and Hₖ → X
    (:data:`STEPS` steps). K = (R + BᵀXB)⁻¹ BᵀXA. A sample is kept when the residual of X is at most
    :data:`RESIDUAL` (relative; NaN and ∞ are not) and A − BK is Schur stable: from Q = 0 the
    iteration can settle on a solution that does not stabilise, which the reference solver avoids.

    Examples
    --------
    >>> k, ok = doubling(np.ones((1, 1, 1)), np.ones((1, 1, 1)), np.ones((1, 1)), np.ones((1, 1)))
    >>> round(float(k[0, 0, 0]), 12), ok.tolist()     # x = 1 + x − x²/(1 + x): x = φ, k = φ/(1 + φ)
    (0.61803398875, [True])
    """
    eye = np.identity(len(q))
    g = b @ np.linalg.solve(r, _t(b))
    h = np.broadcast_to(q, a.shape).copy()
    ak = a.copy()
    with np.errstate(all="ignore"):                  # a sample with no solution overflows to NaN
        for _ in range(STEPS):
            w = eye + g @ h
            wa, wg = np.linalg.solve(w, ak), np.linalg.solve(w, g)
            h, g, ak = h + _t(ak) @ h @ wa, g + ak @ wg @ _t(ak), ak @ wa
        h = 0.5 * (h + _t(h))
        btx = _t(b) @ h
        k = np.linalg.solve(r + btx @ b, btx @ a)
        residual = np.abs(_t(a) @ h @ (a - b @ k) + q - h).max(axis=(1, 2))
        ok = residual <= RESIDUAL * np.maximum(1.0, np.abs(h).max(axis=(1, 2)))
    closed = a[ok] - b[ok] @ k[ok]
    ok[ok] = np.abs(np.linalg.eigvals(closed)).max(axis=1) < 1.0
    return np.where(ok[:, None, None], k, np.nan), ok


def gain_schedule(v_r: np.ndarray, omega_r: np.ndarray, ts: float, q: np.ndarray, r: np.ndarray,
                  method: str = "euler") -> tuple[np.ndarray, np.ndarray]:
    """K(k) (n, 2, 3), ``control.dlqr``'s gain at each operating point, and which were held.

    Parameters
    ----------
    v_r, omega_r : numpy.ndarray
        Reference speed [m/s] and turn rate [rad/s] per sample, shape (n,).
    ts : float
        Sample time [s].
    q, r : array_like
        Q (3, 3) PSD and R (2, 2) PD (arrays or nested lists).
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
    if n == 0:
        raise ValueError("the reference has no samples; LQR has no gain")
    fast, ok = doubling(a, b, q, r)
    for k in range(n):
        if ok[k]:
            gains[k] = fast[k]
            continue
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
