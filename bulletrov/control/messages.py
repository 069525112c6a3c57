"""Payloads that built-in modules exchange on the bus (plug-ins may use their own)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathMsg:
    """A whole path: waypoints (n, 3) north, east, down [m]."""

    waypoints: np.ndarray


@dataclass(frozen=True)
class WaypointPair:
    """The active pair for LOS A: from ``previous`` to ``next`` (index of ``next`` in the path)."""

    previous: np.ndarray
    next: np.ndarray
    index: int
    last: bool  #: ``next`` is the final waypoint
    path: np.ndarray  #: the whole path, for logging


@dataclass(frozen=True)
class Guidance:
    """Desired heading [rad], depth [m] and speed [m/s], with the guidance's own bookkeeping."""

    heading: float
    depth: float
    speed: float
    index: int  #: index of the waypoint being steered towards
    cross_track: float  #: e of eq. 4.19 [m]
    along_track: float  #: s of eq. 4.19 [m]
    done: bool = False  #: the last waypoint is reached


@dataclass(frozen=True)
class PilotCommand:
    """ArduSub-style pilot sticks, each in [-1, 1]: forward (+ ahead), lateral (+ to starboard),
    throttle (+ up), yaw (+ clockwise seen from above, to starboard). A plain sequence of four values
    in this order is read the same way."""

    forward: float = 0.0
    lateral: float = 0.0
    throttle: float = 0.0
    yaw: float = 0.0

    @classmethod
    def of(cls, value: object) -> "PilotCommand":
        """A PilotCommand from a PilotCommand, a mapping with these keys or four numbers."""
        if isinstance(value, PilotCommand):
            return value
        if isinstance(value, dict):
            return cls(**{k: float(v) for k, v in value.items()})
        v = np.asarray(value, dtype=float).ravel()
        if v.shape != (4,):
            raise ValueError(f"a pilot command is forward, lateral, throttle, yaw: got {v.shape[0]} values")
        return cls(*(float(x) for x in v))
