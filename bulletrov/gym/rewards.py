"""The tasks' math, apart from the environment glue: errors, path progress and rewards (pure functions
of arrays, NED/FRD, SI; no simulator and no gymnasium import)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bulletrov.frames import wrap_angle


def effort(action: np.ndarray) -> float:
    """Mean square of a normalised action (0 at rest, 1 at full command), summed in order from 0.0 (not
    BLAS, whose order depends on the build) so that the batched environments give the same bits."""
    a = np.asarray(action, dtype=float).ravel()
    total = 0.0
    for v in a.tolist():
        total += v * v
    return total / a.size if a.size else 0.0


def pose_error(p_ned: np.ndarray, yaw: float, setpoint_ned: np.ndarray, heading: float) -> np.ndarray:
    """(north, east, down [m], heading [rad]) error of a pose from a setpoint; heading wrapped to (-pi, pi]."""
    return np.array([p_ned[0] - setpoint_ned[0], p_ned[1] - setpoint_ned[1], p_ned[2] - setpoint_ned[2],
                     wrap_angle(float(yaw) - float(heading))], dtype=float)


def station_keeping_reward(error: np.ndarray, effort_: float, w_heading: float = 1.0, w_effort: float = 0.1) -> float:
    """-(|position error| [m] + w_heading |heading error| [rad] + w_effort effort) of a :func:`pose_error`."""
    return -(math.sqrt(squared_distance(error)) + w_heading * abs(float(error[3])) + w_effort * effort_)


def squared_distance(error: np.ndarray) -> float:
    """e_n^2 + e_e^2 + e_d^2 [m^2] of a pose error, as products (x ** 2 is the C library's pow, which
    glibc does not round as x * x, and NumPy and numba square)."""
    e0, e1, e2 = float(error[0]), float(error[1]), float(error[2])
    return e0 * e0 + e1 * e1 + e2 * e2


def depth_reward(depth_error: float, heave: float, effort_: float, w_heave: float = 0.5,
                 w_effort: float = 0.1) -> float:
    """-(|depth error| [m] + w_heave |heave speed| [m/s] + w_effort effort)."""
    return -(abs(depth_error) + w_heave * abs(heave) + w_effort * effort_)


class PathPoint(NamedTuple):
    """Where a position lies relative to a polyline path (horizontally)."""

    segment: int  #: index of the segment it is nearest to (from waypoint ``segment`` to ``segment + 1``)
    along: float  #: distance along the path from its start to the nearest point [m]
    cross: float  #: signed cross-track error, positive to the right (starboard) of the path [m]
    tangent: float  #: path direction there [rad] (NED heading)
    depth: float  #: path depth at the nearest point [m]


def path_lengths(path_ned: np.ndarray) -> np.ndarray:
    """Cumulative horizontal length [m] at each waypoint (0 at the first)."""
    d = np.hypot(*np.diff(np.asarray(path_ned, dtype=float)[:, :2], axis=0).T)
    return np.concatenate([[0.0], np.cumsum(d)])


def locate_on_path(path_ned: np.ndarray, cumulative: np.ndarray, p_ned: np.ndarray, start: int = 0,
                   window: int = 3) -> PathPoint:
    """The nearest point of segments ``start .. start + window - 1`` of the path to ``p_ned``
    (searching forward from the segment last found keeps a lawn mower's neighbouring legs apart)."""
    path = np.asarray(path_ned, dtype=float)
    last = len(path) - 2
    best: PathPoint | None = None
    best_d = math.inf
    for i in range(max(0, min(start, last)), min(last, start + window - 1) + 1):
        a, b = path[i], path[i + 1]
        ab = b[:2] - a[:2]
        length2 = float(ab @ ab)
        s = 0.0 if length2 < 1e-12 else min(1.0, max(0.0, float((p_ned[:2] - a[:2]) @ ab) / length2))
        closest = a[:2] + s * ab
        d = float(np.hypot(*(p_ned[:2] - closest)))
        if d < best_d - 1e-12:
            alpha = math.atan2(ab[1], ab[0]) if length2 >= 1e-12 else 0.0
            rel = p_ned[:2] - a[:2]
            cross = float(-math.sin(alpha) * rel[0] + math.cos(alpha) * rel[1])
            best_d = d
            best = PathPoint(i, float(cumulative[i] + s * math.sqrt(length2)), cross, alpha,
                             float(a[2] + s * (b[2] - a[2])))
    assert best is not None
    return best


def path_reward(progress: float, cross: float, depth_error: float, effort_: float, w_cross: float = 0.5,
                w_depth: float = 0.5, w_effort: float = 0.1) -> float:
    """progress along the path [m] this period - w_cross |cross-track| - w_depth |depth error| - w_effort effort."""
    return progress - w_cross * abs(cross) - w_depth * abs(depth_error) - w_effort * effort_
