"""Ocean current at the vehicle: constant, a profile over depth, and a slowly varying part (pure models).

The current is irrotational and uniform over the hull (Fossen 2011, 8.3), evaluated at the CO:

- ``profile``: rows [depth, north, east] (m, m/s), linear between rows and constant beyond the first
  and last (a surface current decaying to a bottom boundary layer, a shear layer);
- ``variation``: each horizontal component plus a first-order Gauss-Markov process
  dx = -x / T dt + noise, of stationary standard deviation ``std`` and time constant T
  (Fossen 2011, eq. 8.56), sampled exactly at the update period.

The engines take the current as a constant over each update period (0.1 s by default). The force of a
changing current on the added mass, (M_RB + M_A) d(nu_c)/dt, is left out: with T of minutes it is
below a millinewton for Minerva.
"""

from __future__ import annotations

import math
import zlib

import numpy as np


def profile_current(profile: np.ndarray, depth: float) -> np.ndarray:
    """(north, east, 0) [m/s] of a depth profile (rows [depth, north, east], depths increasing)."""
    d = profile[:, 0]
    return np.array([float(np.interp(depth, d, profile[:, 1])), float(np.interp(depth, d, profile[:, 2])), 0.0])


class GaussMarkov:
    """Independent first-order Gauss-Markov processes, exactly discretised: x_{k+1} = a x_k + s n_k with
    a = exp(-h / T), s = std sqrt(1 - a^2); starts from its stationary distribution."""

    def __init__(self, std: float, time_constant: float, size: int, rng: np.random.Generator) -> None:
        self.std = float(std)
        self.time_constant = float(time_constant)
        self.rng = rng
        self.x = self.std * rng.standard_normal(size)

    def step(self, h: float) -> np.ndarray:
        a = math.exp(-h / self.time_constant)
        self.x = a * self.x + self.std * math.sqrt(1.0 - a * a) * self.rng.standard_normal(self.x.shape[0])
        return self.x


class CurrentModel:
    """The current [m/s NED] at simulated time t and depth, from the environment configuration."""

    def __init__(self, constant_ned: np.ndarray, profile: np.ndarray | None = None,
                 variation: GaussMarkov | None = None, update_period: float = 0.1) -> None:
        self.constant_ned = np.asarray(constant_ned, dtype=float)
        self.profile = None if profile is None else np.asarray(profile, dtype=float)
        self.variation = variation
        self.update_period = float(update_period)
        self._t: float | None = None

    @classmethod
    def from_config(cls, env, seed: int) -> "CurrentModel":  # type: ignore[no-untyped-def]
        """From an :class:`~bulletrov.config.EnvironmentConfig` (its ``current_ned`` and ``current``)."""
        c = env.current
        if c is None:
            return cls(np.array(env.current_ned))
        variation = None
        if c.variation is not None:
            rng = np.random.default_rng([int(seed), zlib.crc32(b"current")])
            variation = GaussMarkov(c.variation.std, c.variation.time_constant, 2, rng)
        return cls(np.array(env.current_ned), None if c.profile is None else np.array(c.profile), variation,
                   c.update_period)

    @property
    def varies(self) -> bool:
        """Whether the current changes with time or depth (else the engines keep ``constant_ned``)."""
        return self.profile is not None or self.variation is not None

    def max_speed(self) -> float:
        """A bound of the current's speed [m/s]: the fastest profile row or the constant, plus four
        standard deviations of each varying component."""
        if self.profile is not None:
            base = float(np.hypot(self.profile[:, 1], self.profile[:, 2]).max())
        else:
            base = float(np.linalg.norm(self.constant_ned))
        return base + (4.0 * math.sqrt(2.0) * self.variation.std if self.variation is not None else 0.0)

    def at(self, t: float, depth: float) -> np.ndarray:
        """The current [m/s NED] for the update period starting at t [s]; calls advance in time."""
        c = profile_current(self.profile, depth) if self.profile is not None else self.constant_ned.copy()
        if self.variation is not None:
            if self._t is not None and t > self._t:
                self.variation.step(t - self._t)
            c[0:2] += self.variation.x
        self._t = t
        return c
