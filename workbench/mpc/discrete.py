"""Fast, closed-form discretisation of the linearised tracking-error model (no python-control).

The continuous model (REFERENCE.md; paper Eq. 24 with our sign of B) is

    A_c = [[0, ω_r, 0], [−ω_r, 0, v_r], [0, 0, 0]],   B_c = [[1, 0], [0, 0], [0, 1]].

Each method below gives (A, B) for arrays of operating points at once, with the formulas
written so that v_r = 0 and ω_r = 0 need no special case. Tests prove every method equal to
``control.sample_system`` (see :mod:`workbench.mpc.model`) to 1e-12.

- ``euler``: A = I + A_c·Ts, B = B_c·Ts (the paper's Eq. 25);
- ``zoh``: A = exp(A_c·Ts), B = ∫₀^Ts exp(A_c·τ) dτ·B_c (exact for a command held over Ts);
- ``tustin``: A = (I − A_c·Ts/2)⁻¹(I + A_c·Ts/2), B = (I − A_c·Ts/2)⁻¹ B_c·Ts (scipy's bilinear).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

Matrices = tuple[np.ndarray, np.ndarray]
Method = Callable[[np.ndarray, np.ndarray, float], Matrices]


def _empty(v_r: np.ndarray) -> Matrices:
    n = v_r.shape[0]
    return np.zeros((n, 3, 3)), np.zeros((n, 3, 2))


def euler(v_r: np.ndarray, omega_r: np.ndarray, ts: float) -> Matrices:
    """Forward Euler (Eq. 25) for arrays of v_r [m/s], ω_r [rad/s]; returns A (n, 3, 3), B (n, 3, 2).

    Examples
    --------
    >>> a, b = euler(np.array([0.2]), np.array([1.0]), 0.1)
    >>> a[0].round(12).tolist(), b[0].tolist()
    ([[1.0, 0.1, 0.0], [-0.1, 1.0, 0.02], [0.0, 0.0, 1.0]], [[0.1, 0.0], [0.0, 0.0], [0.0, 0.1]])
    """
    a, b = _empty(v_r)
    a[:, 0, 0] = a[:, 1, 1] = a[:, 2, 2] = 1.0
    a[:, 0, 1] = omega_r * ts
    a[:, 1, 0] = -omega_r * ts
    a[:, 1, 2] = v_r * ts
    b[:, 0, 0] = b[:, 2, 1] = ts
    return a, b


def _x_minus_sin_over_x2(x: np.ndarray) -> np.ndarray:
    """(x − sin x)/x², with its Taylor series near 0 (no cancellation).

    Examples
    --------
    >>> x = np.array([1e-3, 0.5])
    >>> bool(np.allclose(_x_minus_sin_over_x2(x), [1e-3 / 6 - 1e-9 / 120, (0.5 - np.sin(0.5)) / 0.25], rtol=1e-12))
    True
    """
    small = np.abs(x) < 0.1
    xs = np.where(small, x, 0.0)
    x2 = xs * xs
    series = xs / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0 * (1.0 - x2 / 110.0))))
    xb = np.where(small, 1.0, x)
    return np.where(small, series, (xb - np.sin(xb)) / (xb * xb))


def zoh(v_r: np.ndarray, omega_r: np.ndarray, ts: float) -> Matrices:
    """Zero-order hold (matrix exponential, closed form); shapes as :func:`euler`.

    Examples
    --------
    >>> a, b = zoh(np.array([0.2]), np.array([0.0]), 0.1)   # straight line: exp is exact polynomial
    >>> (a[0].round(12) + 0.0).tolist(), (b[0].round(12) + 0.0).tolist()
    ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.02], [0.0, 0.0, 1.0]], [[0.1, 0.0], [0.0, 0.001], [0.0, 0.1]])
    """
    a, b = _empty(v_r)
    x = omega_r * ts
    c, s = np.cos(x), np.sin(x)
    sinc = np.sinc(x / np.pi)                  # sin x / x
    half = np.sinc(x / (2.0 * np.pi))          # sin(x/2)/(x/2)
    s1 = ts * sinc                             # sin(ωT)/ω
    c1 = ts * np.sin(x / 2.0) * half           # (1 − cos ωT)/ω
    c2 = 0.5 * ts * ts * half * half           # (1 − cos ωT)/ω²
    d2 = ts * ts * _x_minus_sin_over_x2(x)     # (ωT − sin ωT)/ω²
    a[:, 0, 0] = a[:, 1, 1] = c
    a[:, 0, 1] = s
    a[:, 1, 0] = -s
    a[:, 0, 2] = v_r * c1
    a[:, 1, 2] = v_r * s1
    a[:, 2, 2] = 1.0
    b[:, 0, 0] = s1
    b[:, 1, 0] = -c1
    b[:, 0, 1] = v_r * d2
    b[:, 1, 1] = v_r * c2
    b[:, 2, 1] = ts
    return a, b


def tustin(v_r: np.ndarray, omega_r: np.ndarray, ts: float) -> Matrices:
    """Tustin / bilinear transform (as ``scipy.signal.cont2discrete(method='bilinear')``).

    With p = ω_r·Ts/2 and q = v_r·Ts/2, (I − A_c·Ts/2)⁻¹ = [[1, p, pq], [−p, 1, q], [0, 0, 1 + p²]]/(1 + p²).

    Examples
    --------
    >>> a, b = tustin(np.array([0.0]), np.array([0.0]), 0.1)
    >>> a[0].tolist() == np.eye(3).tolist(), (b[0] + 0.0).tolist()
    (True, [[0.1, 0.0], [0.0, 0.0], [0.0, 0.1]])
    """
    a, b = _empty(v_r)
    p, q = 0.5 * omega_r * ts, 0.5 * v_r * ts
    d = 1.0 / (1.0 + p * p)
    m = np.zeros_like(a)
    m[:, 0, 0] = m[:, 1, 1] = d
    m[:, 0, 1] = p * d
    m[:, 1, 0] = -p * d
    m[:, 0, 2] = p * q * d
    m[:, 1, 2] = q * d
    m[:, 2, 2] = 1.0
    a[:] = 2.0 * m
    a[:, 0, 0] -= 1.0
    a[:, 1, 1] -= 1.0
    a[:, 2, 2] -= 1.0
    b[:, :, 0] = m[:, :, 0] * ts
    b[:, :, 1] = m[:, :, 2] * ts
    return a, b


#: Registry: discretisation method name → fast path.
DISCRETISATIONS: dict[str, Method] = {"euler": euler, "zoh": zoh, "tustin": tustin}


def discretise(v_r: np.ndarray, omega_r: np.ndarray, ts: float, method: str = "euler") -> Matrices:
    """(A, B) of the error model at each operating point (v_r[i], ω_r[i]) by ``method``."""
    return DISCRETISATIONS[method](np.asarray(v_r, dtype=float).reshape(-1),
                                   np.asarray(omega_r, dtype=float).reshape(-1), ts)
