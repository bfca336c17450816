"""Disturbances of a run, so that robustness means something: seeded and recorded per run.

A scenario's optional ``[disturbance]`` table (:class:`Disturbance`, plain data) is turned once
per run into a :class:`DisturbanceRun` that draws every random number up front from
``numpy.random.default_rng(seed)``:

- **pose measurement noise**: the controller sees (x + n_x, y + n_y, θ + n_θ) with
  n ~ N(0, σ²) per component; the recorded pose and the errors stay the true ones;
- **wheel-speed gain error**: each wheel turns at ``gain`` times the speed it was commanded
  (after the limits, Eqs. 9–10), e.g. 0.97 for a 3 % smaller wheel;
- **slip**: each sample, each wheel loses a fraction drawn uniformly from [0, ``slip``] of its
  speed (traction loss);
- **command delay**: the command computed at sample k is applied at k + ``delay``; until then
  the robot receives (0, 0).

Without a ``[disturbance]`` table the simulation loop is bit-identical to the undisturbed one.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import Field

from workbench.files import Definition


#: Largest σ of the pose noise [m or rad].
MAX_NOISE = 100.0
#: Range of a wheel-speed gain [-]: from a wheel turning at 1 % of its command to ten times it.
GAIN_RANGE = (0.01, 10.0)


class Disturbance(Definition):
    """Disturbance settings of a scenario (all off by default). Every value is bounded
    (docs/limits.md): a noise σ is ≥ 0, a gain is positive (a wheel never turns backwards)."""

    pose_noise: Annotated[list[Annotated[float, Field(ge=0, le=MAX_NOISE)]], Field(min_length=3, max_length=3)] = Field(
        [0.0, 0.0, 0.0], description="σ of the pose measurement noise on x [m], y [m], θ [rad] (0 … 100)")
    wheel_gain: Annotated[list[Annotated[float, Field(ge=GAIN_RANGE[0], le=GAIN_RANGE[1])]],
                          Field(min_length=2, max_length=2)] = Field(
        [1.0, 1.0], description="right, left wheel-speed gain [-] (1 = no error; 0.01 … 10)")
    slip: float = Field(0.0, ge=0, lt=1, description="largest per-sample slip fraction of a wheel's speed [-]")
    delay: int = Field(0, ge=0, le=1000, description="command delay k [samples]")
    seed: int = Field(0, ge=0, description="seed of the noise and slip draws")

    def is_active(self) -> bool:
        """Whether anything is disturbed.

        Examples
        --------
        >>> Disturbance().is_active(), Disturbance(delay=1).is_active()
        (False, True)
        """
        return any(s != 0.0 for s in self.pose_noise) or self.wheel_gain != [1.0, 1.0] \
            or self.slip > 0.0 or self.delay > 0

    def meta(self) -> dict[str, Any]:
        """Flat, CSV-ready record of the settings (``runs.csv`` columns ``dist_*``).

        Examples
        --------
        >>> Disturbance(delay=2).meta()["dist_delay"]
        2
        """
        (nx, ny, nt), (gr, gl) = self.pose_noise, self.wheel_gain
        return {"dist_noise_x": nx, "dist_noise_y": ny, "dist_noise_theta": nt, "dist_gain_right": gr,
                "dist_gain_left": gl, "dist_slip": self.slip, "dist_delay": self.delay, "dist_seed": self.seed}


class DisturbanceRun:
    """The runtime side of :class:`Disturbance` for one run of ``n`` samples.

    Examples
    --------
    >>> d = DisturbanceRun(Disturbance(delay=1), 3)
    >>> d.delayed(0, 0.2, 1.0), d.delayed(1, 0.3, 2.0)
    ((0.0, 0.0), (0.2, 1.0))
    """

    def __init__(self, settings: Disturbance, n: int):
        self.settings = settings
        rng = np.random.default_rng(settings.seed)
        self.noise = (rng.standard_normal((n, 3)) * np.asarray(settings.pose_noise)).tolist()
        self.factor = ((1.0 - settings.slip * rng.random((n, 2))) * np.asarray(settings.wheel_gain)).tolist()
        self._queue: list[tuple[float, float]] = [(0.0, 0.0)] * settings.delay + [(0.0, 0.0)] * n

    def measured(self, k: int, x: float, y: float, theta: float) -> tuple[float, float, float]:
        """The pose the controller sees at sample ``k`` [m, m, rad]."""
        nx, ny, nt = self.noise[k]
        return x + nx, y + ny, theta + nt

    def delayed(self, k: int, v: float, omega: float) -> tuple[float, float]:
        """Queue the command of sample ``k``; return the one to apply now [m/s, rad/s]."""
        self._queue[k + self.settings.delay] = (v, omega)
        return self._queue[k]

    def wheels(self, k: int, s_right: float, s_left: float, axle: float) -> tuple[float, float]:
        """Body speeds (v [m/s], ω [rad/s]) the wheels actually produce from the applied wheel-centre
        speeds [m/s] under gain error and slip (Eq. 5 inverted)."""
        fr, fl = self.factor[k]
        sr, sl = s_right * fr, s_left * fl
        return 0.5 * (sr + sl), (sr - sl) / axle
