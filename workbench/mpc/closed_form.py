"""Stacked prediction and the closed-form finite-horizon optimum (paper Eqs. 26–29; REFERENCE.md).

Over the horizon i = 1 … h the prediction e(k+i) = A(k+i−1) e(k+i−1) + B(k+i−1) u(k+i−1)
stacks to E = F e(k) + G U, and the desired errors to E_r = F_r e(k) with F_r = [A_r; …; A_r^h].
Minimising Σ_i (e_r − e)ᵀ Q (e_r − e) + uᵀ R u gives

    U* = (Gᵀ Q̄ G + R̄)⁻¹ Gᵀ Q̄ (F_r − F) e(k) = L e(k),

and only the first move u(k) = L[:2] e(k) is applied. L depends on the reference only, not on
the state, so :func:`horizon_gain` returns it; the command gain follows from it.
"""

from __future__ import annotations

import numpy as np


def decay_powers(a_r: np.ndarray, h: int) -> np.ndarray:
    """F_r: A_r^i for i = 1 … h stacked to shape (3h, 3).

    Examples
    --------
    >>> decay_powers(0.5 * np.eye(3), 2)[:, 0].tolist()
    [0.5, 0.0, 0.0, 0.25, 0.0, 0.0]
    """
    out = np.empty((h, 3, 3))
    p = np.eye(3)
    for i in range(h):
        p = a_r @ p
        out[i] = p
    return out.reshape(3 * h, 3)


def stacked_prediction(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F, G) of E = F e(k) + G U from A(k+i) (h, 3, 3) and B(k+i) (h, 3, 2), i = 0 … h−1.

    Row block i of [F | G] is A(k+i−1)·(row block i−1) with B(k+i−1) placed at column block
    i−1: h small matrix products in all.

    Examples
    --------
    >>> f, g = stacked_prediction(np.stack([np.eye(3)] * 2), np.stack([np.eye(3)[:, :2]] * 2))
    >>> g[3:, :].tolist()[0]
    [1.0, 0.0, 1.0, 0.0]
    """
    h = a.shape[0]
    m = np.zeros((h, 3, 3 + 2 * h))
    row = np.zeros((3, 3 + 2 * h))
    row[:, :3] = np.eye(3)
    for i in range(h):
        row = a[i] @ row
        row[:, 3 + 2 * i: 5 + 2 * i] = b[i]
        m[i] = row
    m2 = m.reshape(3 * h, 3 + 2 * h)
    return m2[:, :3], m2[:, 3:]


def horizon_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, f_r: np.ndarray) -> np.ndarray:
    """L (2h, 3) with U* = L e(k): the closed-form optimum over the horizon.

    Parameters
    ----------
    a, b : numpy.ndarray
        A(k+i) (h, 3, 3) and B(k+i) (h, 3, 2), i = 0 … h−1.
    q, r : numpy.ndarray
        Q (3, 3), PSD, and R (2, 2), PD.
    f_r : numpy.ndarray
        F_r (3h, 3) from :func:`decay_powers`.

    Examples
    --------
    >>> a = np.stack([np.eye(3)]); b = np.stack([0.1 * np.eye(3)[:, [0, 2]]])
    >>> horizon_gain(a, b, np.eye(3), np.zeros((2, 2)) + 1e-12 * np.eye(2), 0.5 * np.eye(3)).round(6).tolist()
    [[-5.0, 0.0, 0.0], [0.0, 0.0, -5.0]]
    """
    h = a.shape[0]
    f, g = stacked_prediction(a, b)
    qg = (q @ g.reshape(h, 3, 2 * h)).reshape(3 * h, 2 * h)   # Q̄ G, block-diagonal Q̄
    hess = g.T @ qg
    idx = np.arange(h)
    hess.reshape(h, 2, h, 2)[idx, :, idx, :] += r               # + R̄
    return np.linalg.solve(hess, qg.T @ (f_r - f))


def hessian_and_gradient(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, f_r: np.ndarray,
                         e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Gᵀ Q̄ G + R̄, Gᵀ Q̄ (F_r − F) e): the cost is Uᵀ H U − 2 cᵀ U + const (for the QP)."""
    h = a.shape[0]
    f, g = stacked_prediction(a, b)
    qg = (q @ g.reshape(h, 3, 2 * h)).reshape(3 * h, 2 * h)
    hess = g.T @ qg
    idx = np.arange(h)
    hess.reshape(h, 2, h, 2)[idx, :, idx, :] += r
    return hess, qg.T @ ((f_r - f) @ e)
