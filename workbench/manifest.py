"""What every run and report records about itself: parameters, input hashes, library versions,
platform. Written to ``runs.csv`` (per run) and ``manifest.json`` (per output folder)."""

from __future__ import annotations

import functools
import importlib.metadata
import platform
import sys
from typing import Any

#: Distributions whose versions are recorded with every run.
LIBRARIES = ("numpy", "scipy", "networkx", "scikit-fuzzy", "control", "pandas", "matplotlib", "osqp", "dask")


def library_versions() -> dict[str, str]:
    """Installed versions of the libraries that can change a result (``"missing"`` if absent)."""
    return dict(_library_versions())


@functools.lru_cache(maxsize=1)
def _library_versions() -> dict[str, str]:
    """Looked up once per process: reading package metadata costs about 10 ms, more than a run."""
    out = {"python": platform.python_version()}
    for name in LIBRARIES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "missing"
    from workbench._version import __version__

    out["workbench"] = __version__
    out["workbench_code"] = code_fingerprint()
    return out


def code_fingerprint() -> str:
    """First 12 hex digits of the SHA-256 of the package's own source files: report and sweep
    caches key on it, so a changed workbench never reuses results of the old one."""
    import hashlib
    from pathlib import Path

    digest = hashlib.sha256()
    root = Path(__file__).resolve().parent   # the package folder
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def platform_info() -> dict[str, str]:
    """Machine and interpreter facts for a manifest."""
    return {"platform": platform.platform(), "machine": platform.machine(),
            "python_implementation": platform.python_implementation(), "executable": sys.executable}


def run_meta(loaded: Any, controller: Any) -> dict[str, Any]:
    """Flat, CSV-ready description of a run: scenario parameters, controller parameters (prefixed
    ``param_``), file hashes and library versions (prefixed ``version_``)."""
    sc = loaded.scenario
    meta: dict[str, Any] = {
        "scenario_file": str(loaded.path) if loaded.path else "",
        "scenario_sha256": loaded.sha256,
        "trajectory": sc.trajectory.name,
        "direction": sc.trajectory.direction,
        "ts": sc.simulation.ts,
        "duration": sc.simulation.duration,
        "integrator": sc.simulation.integrator,
        "x0": sc.initial.pose[0], "y0": sc.initial.pose[1], "theta0": sc.initial.pose[2],
        "s_max": sc.robot.s_max, "omega_max": sc.robot.omega_max,
        "beta_max": sc.robot.max_wheel_acceleration,
    }
    for key, value in sorted(controller.params.items()):
        meta[key if key.endswith("_sha256") else f"param_{key}"] = value if isinstance(value, (int, float, str, bool)) else str(value)
    for key, value in library_versions().items():
        meta[f"version_{key}"] = value
    return meta
