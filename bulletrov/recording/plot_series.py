"""The series the plots draw, as pure functions of a run's arrays (NumPy only, no matplotlib), so that
what a figure shows is tested without reading pixels.

- Angles are drawn wrapped to [-180, 180) deg with the line broken (NaN) where it wraps, instead of
  unwound (a vehicle circling for two minutes unwound to -1850 deg, and roll and pitch, on the same
  axis, became a flat line).
- The cross-track error of a LOS guidance is measured from the active path segment; at a waypoint
  switch it jumps by the geometry of the new segment (the vehicle is still ``acceptance_radius`` off
  the new line), not by any motion. Drawn per segment, the line is broken at every switch.
"""

from __future__ import annotations

import numpy as np

#: a step between consecutive samples larger than this [deg] is a wrap, not motion
WRAP_JUMP_DEG = 180.0


def wrap_deg(angle_rad: np.ndarray) -> np.ndarray:
    """Angles [rad] as degrees in [-180, 180)."""
    deg = np.degrees(np.asarray(angle_rad, dtype=float))
    return (deg + 180.0) % 360.0 - 180.0


def break_where(t: np.ndarray, y: np.ndarray, breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) with a NaN point inserted before every sample ``i`` where ``breaks[i]`` (bool, one per
    sample; the first is ignored), so that one matplotlib line is drawn in pieces."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    at = np.flatnonzero(np.asarray(breaks, dtype=bool)[1:]) + 1
    if not len(at):
        return t, y
    return np.insert(t, at, np.nan), np.insert(y, at, np.nan)


def wrapped_angle_line(t: np.ndarray, angle_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t, deg): an angle [rad] wrapped to [-180, 180) deg, broken where it wraps (so no line crosses
    the axis from +180 to -180). NaN in the angle stays NaN."""
    deg = wrap_deg(angle_rad)
    step = np.abs(np.diff(deg, prepend=deg[:1]))
    return break_where(t, deg, step > WRAP_JUMP_DEG)


def attitude_lines(t: np.ndarray, euler_rad: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{"roll", "pitch", "yaw"}: (t, deg) of zyx Euler angles (rows, 3) [rad]. Roll and pitch as they
    are (a vehicle's stay within +-90 deg), yaw wrapped to [-180, 180) and broken at its wraps."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(euler_rad, dtype=float)
    return {"roll": (t, np.degrees(e[:, 0])), "pitch": (t, np.degrees(e[:, 1])),
            "yaw": wrapped_angle_line(t, e[:, 2])}


def segment_switches(index: np.ndarray) -> np.ndarray:
    """bool per sample: True where the active segment (``waypoint_index``) differs from the previous
    sample's (a NaN index, under DP, counts as a segment of its own)."""
    idx = np.asarray(index, dtype=float)
    out = np.zeros(len(idx), dtype=bool)
    if len(idx) > 1:
        a, b = idx[1:], idx[:-1]
        out[1:] = ~((a == b) | (np.isnan(a) & np.isnan(b)))
    return out


def cross_track_line(t: np.ndarray, cross_track: np.ndarray, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t, e): the cross-track error [m] per path segment, the line broken at every waypoint switch."""
    return break_where(t, cross_track, segment_switches(index))


def cross_track_by_parity(t: np.ndarray, cross_track: np.ndarray, index: np.ndarray,
                          ) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The per-segment line of :func:`cross_track_line` as two lines, the segments of even and of odd
    ``waypoint_index`` (drawn in two colours, neighbouring segments tell apart); each NaN elsewhere."""
    idx = np.asarray(index, dtype=float)
    e = np.asarray(cross_track, dtype=float)
    odd = np.mod(idx, 2) == 1
    even = np.mod(idx, 2) == 0
    return (cross_track_line(t, np.where(even, e, np.nan), index),
            cross_track_line(t, np.where(odd, e, np.nan), index))


def switch_times(t: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The times [s] at which the active segment changed to a real segment (not to NaN)."""
    idx = np.asarray(index, dtype=float)
    sw = segment_switches(idx) & ~np.isnan(idx)
    return np.asarray(t, dtype=float)[sw]


def track_ends(north: np.ndarray, east: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """((east, north) of the start, (east, north) of the end): the first and last finite points."""
    ok = np.flatnonzero(np.isfinite(north) & np.isfinite(east))
    if not len(ok):
        return (np.nan, np.nan), (np.nan, np.nan)
    i, j = ok[0], ok[-1]
    return (float(east[i]), float(north[i])), (float(east[j]), float(north[j]))


#: the units a compare figure shows a state's difference in, and the factor from SI
DIFFERENCE_UNITS = {"north": ("cm", 100.0), "east": ("cm", 100.0), "down": ("cm", 100.0),
                    "roll": ("deg", 180.0 / np.pi), "pitch": ("deg", 180.0 / np.pi), "yaw": ("deg", 180.0 / np.pi),
                    "u": ("cm/s", 100.0), "v": ("cm/s", 100.0), "w": ("cm/s", 100.0),
                    "p": ("deg/s", 180.0 / np.pi), "q": ("deg/s", 180.0 / np.pi), "r": ("deg/s", 180.0 / np.pi)}


def difference_in_display_units(diff: np.ndarray, names: list[str]) -> np.ndarray:
    """(rows, states) differences in SI (m, rad, m/s, rad/s; angles already wrapped) in the units of
    :data:`DIFFERENCE_UNITS` (cm, deg, cm/s, deg/s)."""
    return np.asarray(diff, dtype=float) * np.array([DIFFERENCE_UNITS[n][1] for n in names])


def distance_to_path(north: np.ndarray, east: np.ndarray, path_ne: np.ndarray,
                     max_pairs: int = 20_000_000) -> np.ndarray | None:
    """Shortest horizontal distance [m] of each point to the path polyline (n, 2+), continuous through
    the corners (unlike the per-segment cross-track); None when points x segments exceed
    ``max_pairs`` (a path of many thousands of waypoints) or the path has no segment. Computed in
    blocks of points, so memory stays small."""
    path = np.asarray(path_ne, dtype=float)[:, :2]
    segments = len(path) - 1
    if segments < 1 or len(north) * segments > max_pairs:
        return None
    from bulletrov.control.paths import distance_to_path as shortest

    points = np.column_stack([north, east])
    block = max(1, 200_000 // segments)
    return np.concatenate([shortest(points[i:i + block], path) for i in range(0, len(points), block)]
                          or [np.zeros(0)])
