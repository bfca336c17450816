"""Cubic smoothing splines for measured trajectories, in time linear in the number of points.

:func:`smoothing_spline` minimises the same criterion as :func:`scipy.interpolate.make_smoothing_spline`,

    Σ_i (y_i − f(t_i))² + λ ∫ f''(t)² dt,

over cubic splines, and chooses λ by generalised cross-validation (GCV) unless it is given. SciPy's
function is the reference (``tests/test_smoothing.py`` compares the two): for a given λ and
knots at every point the two fits are the same spline. SciPy computes GCV with a Python loop
per point and per trial λ (about 1 ms per point, 88 s for a 100 000-row CSV), so we compute it
differently, with the same criterion:

- the spline is written in the cubic B-spline basis of :class:`scipy.interpolate.BSpline` with
  its knots at the points (at most :data:`MAX_KNOTS` of them, evenly spread over the points
  when there are more: an O'Sullivan penalised spline, Wand & Ormerod 2008, which is the exact
  smoothing spline when every point is a knot);
- the normal equations (BᵀB + λΩ) c = Bᵀy are banded (bandwidth 3), Ω = ∫ B''ᵀB'' exactly
  (B'' is piecewise linear: Ω = D₂ᵀ G₁ D₂ with D₂ the second-difference map onto degree-1
  B-splines and G₁ their Gram matrix);
- GCV(λ) = n·RSS(λ) / (n − tr S(λ))² needs tr S(λ) = tr((BᵀB + λΩ)⁻¹ BᵀB): only the band of
  the inverse enters, which the Hutchinson–de Hoog recursion gives from the banded Cholesky
  factor, for all trial λ at once (one vectorised pass over the knots).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import cholesky_banded, cho_solve_banded

#: Most knots of a fitted spline; more points than this share knots (docs/limits.md).
MAX_KNOTS = 2000
#: Trial values of log10(λ / λ₀) for GCV (λ₀ makes the penalty and the data terms comparable).
LOG_GRID = np.linspace(-6.0, 16.0, 45)
_K = 3          # cubic
_BAND = _K      # bandwidth of the normal equations


def _knots(t: np.ndarray) -> np.ndarray:
    """Full knot vector: breakpoints at the points (or evenly spread among them), ends repeated."""
    n = len(t)
    if n <= MAX_KNOTS:
        brk = t
    else:
        brk = t[np.unique(np.round(np.linspace(0, n - 1, MAX_KNOTS)).astype(int))]
    return np.r_[[brk[0]] * _K, brk, [brk[-1]] * _K]


def _banded(sym: Any, m: int) -> np.ndarray:
    """Upper banded storage (bandwidth 3) of a sparse symmetric m×m matrix."""
    dense_diag = np.zeros((_BAND + 1, m))
    coo = sym.tocoo()
    keep = (coo.col >= coo.row) & (coo.col - coo.row <= _BAND)
    r, c, v = coo.row[keep], coo.col[keep], coo.data[keep]
    np.add.at(dense_diag, (_BAND - (c - r), c), v)
    return dense_diag


def _penalty(knots: np.ndarray, m: int) -> np.ndarray:
    """Ω_ij = ∫ B_i''(t) B_j''(t) dt in upper banded storage (exact)."""
    from scipy import sparse

    def diff(knots_: np.ndarray, k: int, size: int) -> "sparse.csr_matrix":
        # d/dt Σ c_i B_{i,k} = Σ k (c_i − c_{i−1}) / (t_{i+k} − t_i) B_{i,k−1}
        span = knots_[k + 1:k + size] - knots_[1:size]
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.where(span > 0, k / np.where(span > 0, span, 1.0), 0.0)
        rows = np.arange(size - 1)
        return sparse.csr_matrix((np.r_[-w, w], (np.r_[rows, rows], np.r_[rows, rows + 1])), shape=(size - 1, size))

    d2 = diff(knots[1:-1], _K - 1, m - 1) @ diff(knots, _K, m)            # onto degree-1 B-splines
    lin = knots[2:-2]                                                     # their knot vector (m − 2 hats)
    h = np.diff(lin)
    main = (np.r_[h, 0.0] + np.r_[0.0, h])[: m - 2 + 1] / 3.0
    g1 = sparse.diags([main[1:m - 1], h[1:m - 2] / 6.0, h[1:m - 2] / 6.0], [0, 1, -1], shape=(m - 2, m - 2))
    return _banded(d2.T @ g1 @ d2, m)


def _band_matvec(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(A x) for A symmetric in upper banded storage, x of shape (m,) or (L, m)."""
    m = ab.shape[-1]
    out = ab[..., _BAND, :] * x
    for d in range(1, _BAND + 1):
        out[..., :m - d] += ab[..., _BAND - d, d:] * x[..., d:]
        out[..., d:] += ab[..., _BAND - d, d:] * x[..., :m - d]
    return out


def _trace(u: np.ndarray, gram: np.ndarray) -> np.ndarray:
    """tr((UᵀU)⁻¹ G) for upper banded Cholesky factors ``u`` (L, 4, m) and G (4, m) banded.

    Only the band of Σ = (UᵀU)⁻¹ is needed; the Hutchinson & de Hoog (1985) recursion gives it
    from the last row up: for j ≥ i, Σ_ij = δ_ij / U_ii² − (1/U_ii) Σ_{k=i+1}^{i+3} U_ik Σ_kj.
    All λ are carried at once (arrays over L), so the Python loop runs once over the knots; it
    keeps only the 3×3 block of Σ below row i and adds each row's share of the trace as it goes."""
    n_l, _, m = u.shape
    ext = np.zeros((n_l, _BAND + 1, m + _BAND))
    ext[:, :, :m] = u
    inv = 1.0 / u[:, _BAND, :]                                            # (L, m)
    idx = np.arange(m)
    va, vb, vc = (np.ascontiguousarray((ext[:, _BAND - d, idx + d] * inv).T) for d in (1, 2, 3))   # U_{i,i+d}/U_ii
    inv2 = np.ascontiguousarray((inv * inv).T)
    gpad = np.zeros((_BAND + 1, m + _BAND))
    gpad[:, :m] = gram
    g0, g1, g2, g3 = (gpad[_BAND - d, idx + d].tolist() for d in range(4))   # G_{i,i+d}
    zero = np.zeros(n_l)
    w00 = w01 = w02 = w11 = w12 = w22 = zero     # Σ of rows/columns i+1 … i+3 (w_ab = Σ_{i+1+a, i+1+b})
    tr = np.zeros(n_l)
    for i in range(m - 1, -1, -1):
        a, b, c = va[i], vb[i], vc[i]
        x1 = -(a * w00 + b * w01 + c * w02)                               # Σ_{i,i+1}
        x2 = -(a * w01 + b * w11 + c * w12)                               # Σ_{i,i+2}
        x3 = -(a * w02 + b * w12 + c * w22)                               # Σ_{i,i+3}
        d = inv2[i] - (a * x1 + b * x2 + c * x3)                          # Σ_ii
        tr += d * g0[i] + 2.0 * (x1 * g1[i] + x2 * g2[i] + x3 * g3[i])
        w00, w01, w02, w11, w12, w22 = d, x1, x2, w00, w01, w11
    return tr


def _fit(gram: np.ndarray, omega: np.ndarray, rhs: np.ndarray, lams: np.ndarray
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients (L, m, d), tr S (L,) and which λ could be factorised (L,) for each trial λ."""
    m = gram.shape[1]
    ok = np.ones(len(lams), dtype=bool)
    factors = np.empty((len(lams), _BAND + 1, m))
    for j, lam in enumerate(lams):
        try:
            factors[j] = cholesky_banded(gram + lam * omega)
        except np.linalg.LinAlgError:
            ok[j] = False           # λ out of reach of double precision for these knots
            factors[j] = 0.0
            factors[j, _BAND] = 1.0
    coef = np.stack([cho_solve_banded((f, False), rhs) for f in factors])
    return coef, _trace(factors, gram), ok


def smoothing_spline(t: np.ndarray, y: np.ndarray, lam: float | None = None) -> tuple[BSpline, np.ndarray]:
    """The cubic smoothing spline of the points (t_i, y_i) and its λ, one per column of ``y``.

    ``t`` must increase strictly (n ≥ 5 points); ``y`` is (n,) or (n, d) (columns share the
    knots; each gets its own λ). ``lam`` fixes λ for every column (0 interpolates, as closely as
    the knots allow: λ₀·10⁻¹⁰), else GCV chooses it from :data:`LOG_GRID`, refined by a parabola
    through the best grid point and its neighbours. A λ the points cannot carry raises
    :class:`numpy.linalg.LinAlgError`.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 20)
    >>> spl, _ = smoothing_spline(t, 2.0 * t + 1.0)       # a line is never smoothed away
    >>> bool(np.allclose(spl(t), 2.0 * t + 1.0))
    True
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    cols = y.reshape(len(t), -1)
    knots = _knots(t)
    m = len(knots) - _K - 1
    basis = BSpline.design_matrix(t, knots, _K)
    gram = _banded(basis.T @ basis, m)
    omega = _penalty(knots, m)
    rhs = np.asarray(basis.T @ cols)                                        # (m, d)
    lam0 = float(np.sum(gram[_BAND])) / max(float(np.sum(omega[_BAND])), 1e-300)   # penalty ≈ data term
    if lam is not None:
        lams = np.full(cols.shape[1], float(lam) if lam > 0 else lam0 * 1e-10)
    else:
        lams = _gcv_lambda(basis, cols, gram, omega, rhs, lam0 * 10.0 ** LOG_GRID)
    coef = np.empty_like(rhs)
    for j, lam_j in enumerate(lams):
        coef[:, j] = cho_solve_banded((cholesky_banded(gram + lam_j * omega), False), rhs[:, j])
    return BSpline(knots, coef if y.ndim == 2 else coef[:, 0], _K, extrapolate=False), lams


def _gcv_lambda(basis: Any, cols: np.ndarray, gram: np.ndarray, omega: np.ndarray, rhs: np.ndarray,
                lams: np.ndarray) -> np.ndarray:
    """λ minimising GCV(λ) = n·RSS(λ) / (n − tr S(λ))² for each column (n − tr S ≥ 1 required).

    RSS is computed in coefficient space against a pilot fit c_p (the smallest λ):
    RSS = ‖y'‖² − 2 (c − c_p)ᵀ Bᵀy' + (c − c_p)ᵀ BᵀB (c − c_p) with y' = y − B c_p, so no sum
    over the n points is repeated per λ and nothing cancels catastrophically."""
    n = cols.shape[0]
    coef, tr, ok = _fit(gram, omega, rhs, lams)
    ok &= n - tr >= 1.0
    if not ok.any():
        raise np.linalg.LinAlgError("no smoothing parameter can be used with these points")
    pilot = coef[int(np.argmax(ok))]                                            # (m, d)
    resid = cols - basis @ pilot                                                # (n, d)
    r2 = np.asarray(basis.T @ resid)                                            # (m, d)
    dc = coef - pilot[None]                                                     # (L, m, d)
    gdc = np.stack([_band_matvec(gram, dc[j].T).T for j in range(len(lams))])
    rss = np.sum(resid * resid, axis=0)[None] - 2.0 * np.einsum("lmd,md->ld", dc, r2) + np.einsum("lmd,lmd->ld", dc, gdc)
    score = np.log(n * np.maximum(rss, 1e-300)) - 2.0 * np.log(np.maximum(n - tr, 1.0))[:, None]
    score[~ok] = np.inf
    out = np.empty(cols.shape[1])
    x = np.log10(lams)
    for j in range(cols.shape[1]):
        b = int(np.argmin(score[:, j]))
        out[j] = lams[b]
        if 0 < b < len(lams) - 1 and np.all(np.isfinite(score[b - 1:b + 2, j])):   # vertex of the parabola
            s0, s1, s2 = score[b - 1:b + 2, j]
            curv = s0 - 2.0 * s1 + s2
            if curv > 0:
                out[j] = 10.0 ** (x[b] + 0.5 * (x[b + 1] - x[b]) * (s0 - s2) / curv)
    return out
