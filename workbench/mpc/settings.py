"""The MPC settings file (``settings/mpc.toml``): one ``[mpc]`` table, validated once.

Every key has one documented default (the Klančar–Škrjanc textbook values, REFERENCE.md)::

    [mpc]
    horizon = 4                          # h, prediction horizon [samples], >= 1
    q = [1.0, 40.0, 0.1]                 # Q: 3 diagonal entries or a 3×3 matrix; symmetric PSD
    r = [1e-3, 1e-3]                     # R: 2 diagonal entries or a 2×2 matrix; symmetric PD
    a_r = [0.65, 0.65, 0.65]             # A_r: desired error decay per sample, |eig| < 1
    feedforward = "klancar"              # or "paper_eq19" (Eq. 19 as printed)
    frozen_a = false                     # true: A(k) held over the horizon
    discretisation = "euler"             # euler (Eq. 25), zoh, tustin
    [mpc.qp]                             # the constrained variant (controller "mpc_qp") only
    eps_abs = 1e-6 …                     # see QPSettings

Cross-field checks (sizes, symmetry, definiteness, eigenvalues) are field validators, so all
problems of a file are reported together, each located (``settings/mpc.toml: mpc.q: ...``).
Matrices are stored as full nested lists (JSON-ready); :meth:`MPCSettings.matrices` gives NumPy.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, ClassVar, Mapping

import numpy as np
from pydantic import AfterValidator, Field, field_validator

from workbench.errors import InputError, Problem
from workbench.files import Definition, one_of, parse_toml, read_user_file, sha256_text, validate
from workbench.mpc.discrete import DISCRETISATIONS
from workbench.mpc.feedforward import FEEDFORWARD
from workbench.trajectory import LOOKAHEAD

Matrix = list[list[float]]


def _diag(values: list[float]) -> Matrix:
    return [[float(values[i]) if i == j else 0.0 for j in range(len(values))] for i in range(len(values))]


def as_matrix(value: Any) -> Any:
    """A flat list of numbers is a diagonal; anything else passes through to type validation.

    Examples
    --------
    >>> as_matrix([1, 2])
    [[1.0, 0.0], [0.0, 2.0]]
    >>> as_matrix([[1, 0], [0, 1]])
    [[1, 0], [0, 1]]
    """
    if isinstance(value, list) and value and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
        return _diag(value)
    return value


def check_shape(m: Matrix, n: int) -> np.ndarray:
    """``m`` as an n×n array, or ValueError saying what shape it has.

    Examples
    --------
    >>> check_shape([[1.0, 2.0]], 2)
    Traceback (most recent call last):
    ...
    ValueError: must be 2×2 (2 diagonal entries or 2 rows of 2), got 1 row(s) of lengths [2]
    """
    if len(m) != n or any(len(row) != n for row in m):
        raise ValueError(f"must be {n}×{n} ({n} diagonal entries or {n} rows of {n}), "
                         f"got {len(m)} row(s) of lengths {[len(row) for row in m]}")
    return np.array(m, dtype=float)


def _symmetric(a: np.ndarray) -> None:
    if not np.allclose(a, a.T, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(a).max()))):
        raise ValueError("must be symmetric")


def _lowest_eigenvalue(v: Any, n: int) -> tuple[float, np.ndarray]:
    """Smallest eigenvalue of the symmetric n×n weight ``v`` (shape and symmetry checked), and the array."""
    a = check_shape(v, n)
    _symmetric(a)
    return float(np.linalg.eigvalsh(a).min()), a


class QPSettings(Definition):
    """OSQP settings of the constrained variant and its constraint margin."""

    eps_abs: float = Field(default=1e-6, ge=1e-12, le=1.0, description="OSQP absolute tolerance (1e-12 … 1: below, "
                                                                          "double precision cannot deliver it)")
    eps_rel: float = Field(default=1e-6, ge=1e-12, le=1.0, description="OSQP relative tolerance (1e-12 … 1)")
    max_iter: int = Field(default=4000, ge=1, le=20_000, description="OSQP iteration limit per step (at most 20 000, "
                                                                       "about 0.2 s per step at h = 4 on a laptop core)")
    polish: bool = Field(default=False, description="OSQP solution polishing; off because OSQP 1.1.3 prints to stdout when it is on, even with verbose off")
    warm_start: bool = Field(default=True, description="start each solve from the previous solution shifted by one sample")
    margin: float = Field(default=1e-4, ge=0, description="constraint tightening [m/s, rad/s] absorbing solver tolerance; "
                                                          "checked against the robot when mpc_qp is built: at least "
                                                          "eps_abs + eps_rel·max(S_max, Ω_max, β_max·Ts), at most "
                                                          "β_max·Ts/(2 + D/2) (workbench.mpc.qp)")
    initial_wheel_speeds: list[float] | None = Field(default=None, min_length=2, max_length=2,
                                                     description="wheel-centre speeds (right, left) [m/s] before the first step; "
                                                                 "default: the scenario's initial.wheel_speeds")


class MPCSettings(Definition):
    """Klančar–Škrjanc MPC settings; see the module docstring for each key."""

    horizon: int = Field(default=4, ge=1, le=LOOKAHEAD, description="h, prediction horizon [samples], at most the reference look-ahead")
    q: Matrix = Field(default_factory=lambda: _diag([1.0, 40.0, 0.1]), description="Q, error weight (3×3, PSD)")
    r: Matrix = Field(default_factory=lambda: _diag([1e-3, 1e-3]), description="R, input weight (2×2, PD)")
    a_r: Matrix = Field(default_factory=lambda: _diag([0.65, 0.65, 0.65]), description="A_r, desired decay (3×3)")
    feedforward: Annotated[str, AfterValidator(one_of("feedforward", FEEDFORWARD))] = Field(default="klancar", description="klancar: [v_r cos e3, ω_r]; paper_eq19: [S_r, Ω_r cos e3]")
    frozen_a: bool = Field(default=False, description="hold A(k) over the horizon instead of A(k+i)")
    discretisation: Annotated[str, AfterValidator(one_of("discretisation method", DISCRETISATIONS))] = Field(default="euler", description="euler (Eq. 25), zoh or tustin")
    qp: QPSettings = QPSettings()

    _as_matrix = field_validator("q", "r", "a_r", mode="before")(classmethod(lambda cls, v: as_matrix(v)))

    @field_validator("q")
    @classmethod
    def _q(cls, v: Matrix) -> Matrix:
        low, a = _lowest_eigenvalue(v, 3)
        if low < -1e-12 * max(1.0, float(np.abs(a).max())):
            raise ValueError(f"must be positive semi-definite, smallest eigenvalue {low:.6g}")
        return v

    @field_validator("r")
    @classmethod
    def _r(cls, v: Matrix) -> Matrix:
        low, _ = _lowest_eigenvalue(v, 2)
        if low <= 0.0:
            raise ValueError(f"must be positive definite, smallest eigenvalue {low:.6g}")
        return v

    @field_validator("a_r")
    @classmethod
    def _a_r(cls, v: Matrix) -> Matrix:
        a = check_shape(v, 3)
        rho = float(np.abs(np.linalg.eigvals(a)).max())
        if rho >= 1.0:
            raise ValueError(f"eigenvalues must lie inside the unit disc (desired error decay), spectral radius {rho:.6g}")
        return v

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Q, R, A_r) as NumPy arrays."""
        return np.array(self.q), np.array(self.r), np.array(self.a_r)


class MPCFile(Definition):
    """A settings file: a single ``[mpc]`` table."""

    file_kind: ClassVar[str] = "mpc"
    mpc: MPCSettings = MPCSettings()


def _nest(options: Mapping[str, Any]) -> dict[str, Any]:
    """``{"qp.max_iter": 5}`` → ``{"qp": {"max_iter": 5}}`` (``--set mpc.qp.max_iter=5``)."""
    out: dict[str, Any] = {}
    for key, value in options.items():
        parts = key.split(".")
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise InputError(Problem("argument --set", key, f"'{part}' is not a table"))
        node[parts[-1]] = value
    return out


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def load_settings(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None,
                  source: str = "argument --set") -> tuple[MPCSettings, dict[str, str]]:
    """Settings from ``path`` (or the defaults) with ``overrides`` on top; also the file hashes.

    Problems in the file are located in the file (``settings/mpc.toml: mpc.q: ...``); problems
    in the overrides are located in ``source`` (``options of controller 'mpc': mpc.horizon: ...``).

    Examples
    --------
    >>> s, _ = load_settings(None, {"horizon": 8})
    >>> s.horizon, s.q[1][1]
    (8, 40.0)
    >>> load_settings(None, {"horizon": 0, "discretisation": "zho"})
    Traceback (most recent call last):
    ...
    workbench.errors.InputError: argument --set: mpc.horizon: must be >= 1, got 0
    argument --set: mpc.discretisation: unknown discretisation method 'zho' (did you mean 'zoh'?); valid: euler, tustin, zoh
    """
    hashes: dict[str, str] = {}
    data: dict[str, Any] = {}
    if path is not None:
        content = read_user_file(path, "mpc")
        raw = parse_toml(content, str(path))
        validate(MPCFile, raw, str(path))
        data = dict(raw.get("mpc", {}))
        hashes["settings_sha256"] = sha256_text(content)
    if overrides:
        data = _merge(data, _nest(overrides))
        return validate(MPCFile, {"mpc": data}, source).mpc, hashes
    return MPCFile.model_validate({"mpc": data}).mpc, hashes


def dumps(settings: MPCSettings) -> str:
    """TOML text of ``settings`` as a ``[mpc]`` file (full matrices); :func:`loads` reads it back.

    Examples
    --------
    >>> loads(dumps(MPCSettings(horizon=8))) == MPCSettings(horizon=8)
    True
    """
    import tomli_w

    return tomli_w.dumps({"mpc": settings.model_dump(exclude_none=True)})   # TOML has no null: unset keys are left out


def loads(text: str, source: str = "<string>") -> MPCSettings:
    """Settings from TOML text with an ``[mpc]`` table (problems located in ``source``)."""
    return validate(MPCFile, parse_toml(text, source), source).mpc


def check_file(path: Path) -> list[Problem]:
    """``workbench check`` for an MPC settings file: raises InputError for errors, no warnings."""
    load_settings(path)
    return []
