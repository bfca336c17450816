"""Feedforward variants of the Klančar–Škrjanc MPC (paper Eqs. 15 and 19; REFERENCE.md).

The command is v = v_ff − u1, ω = ω_ff − u2, where u = (u1, u2) is the feedback of the
error model e(k+1) = A e(k) + B u(k) with B = B_c·Ts, B_c = [[1, 0], [0, 0], [0, 1]] (the paper's
Eq. 24 writes −1 entries because its v_FB enters with the other sign: v_FB = −u).

- ``klancar`` (default): v_ff = v_r cos e3, ω_ff = ω_r — the authors' own code;
- ``paper_eq19``: v_ff = S_r, ω_ff = Ω_r cos ε3 — Eq. 19 exactly as printed.

Both agree at e3 = 0, so the linearised model (and the closed form) is the same for both.
"""

from __future__ import annotations

import math
from typing import Callable

#: f(v_r [m/s], ω_r [rad/s], e3 [rad]) -> (v_ff [m/s], ω_ff [rad/s]).
Feedforward = Callable[[float, float, float], tuple[float, float]]


def klancar(v_r: float, omega_r: float, e3: float) -> tuple[float, float]:
    """[v_r cos e3, ω_r] (Klančar & Škrjanc's code).

    Examples
    --------
    >>> klancar(0.2, 1.0, 0.0)
    (0.2, 1.0)
    >>> round(klancar(0.2, 1.0, math.pi / 3)[0], 12)
    0.1
    """
    return v_r * math.cos(e3), omega_r


def paper_eq19(v_r: float, omega_r: float, e3: float) -> tuple[float, float]:
    """[S_r, Ω_r cos ε3] (the paper's Eq. 19 as printed).

    Examples
    --------
    >>> v, w = paper_eq19(0.2, 1.0, math.pi / 3)
    >>> v, round(w, 12)
    (0.2, 0.5)
    """
    return v_r, omega_r * math.cos(e3)


#: Registry: name → feedforward law.
FEEDFORWARD: dict[str, Feedforward] = {"klancar": klancar, "paper_eq19": paper_eq19}
