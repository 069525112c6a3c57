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
