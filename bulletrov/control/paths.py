"""Path shapes (thesis Table 4.2) as waypoint arrays, and smoothing (pure functions).

Every shape starts at the vehicle's initial position and is laid out along its initial heading
(``start_ned``, ``heading``); depths are NED down [m]. Waypoints are an (n, 3) array north, east, down.
"""

from __future__ import annotations

import math

import numpy as np


def _pieces(extent: float, spacing: float) -> int:
    """Pieces of at most ``spacing`` covering ``extent`` (an exact multiple is not rounded up)."""
    return int(math.ceil(extent / spacing - 1e-9))


def _rotate(along: np.ndarray, across: np.ndarray, heading: float) -> tuple[np.ndarray, np.ndarray]:
    """(along, across-to-starboard) offsets -> (north, east) offsets for a heading [rad]."""
    c, s = math.cos(heading), math.sin(heading)
    return along * c - across * s, along * s + across * c


def straight(start_ned: np.ndarray, heading: float, length: float, spacing: float,
             end_ned: np.ndarray | None = None) -> np.ndarray:
    """A straight line from the start through ``end_ned`` (or ``length`` along the heading)."""
    start = np.asarray(start_ned, dtype=float)
    end = np.asarray(end_ned, dtype=float) if end_ned is not None else \
        start + np.array([length * math.cos(heading), length * math.sin(heading), 0.0])
    n = max(2, _pieces(float(np.linalg.norm(end - start)), spacing) + 1)
    return start + np.linspace(0.0, 1.0, n)[:, None] * (end - start)


def sine(start_ned: np.ndarray, heading: float, length: float, amplitude: float, wavelength: float,
         spacing: float) -> np.ndarray:
    """A sine wave in the north-east plane, starting at the start point, constant depth."""
    n = max(2, _pieces(length, spacing) + 1)
    along = np.linspace(0.0, length, n)
    across = amplitude * np.sin(2.0 * math.pi * along / wavelength)
    dn, de = _rotate(along, across, heading)
    start = np.asarray(start_ned, dtype=float)
    return np.column_stack([start[0] + dn, start[1] + de, np.full(n, start[2])])


def lawn_mower(start_ned: np.ndarray, heading: float, length: float, width: float, legs: int) -> np.ndarray:
    """Back and forth legs of ``length`` along the heading, stepping ``width`` to starboard: the corners."""
    pts_along, pts_across = [], []
    for i in range(legs):
        a0, a1 = (0.0, length) if i % 2 == 0 else (length, 0.0)
        pts_along += [a0, a1]
        pts_across += [i * width, i * width]
    dn, de = _rotate(np.array(pts_along), np.array(pts_across), heading)
    start = np.asarray(start_ned, dtype=float)
    return np.column_stack([start[0] + dn, start[1] + de, np.full(len(dn), start[2])])


def spiral(start_ned: np.ndarray, heading: float, radius: float, turns: float, depth_change: float,
           spacing: float) -> np.ndarray:
    """A circle to starboard through the start point with a constant change of depth (a helix)."""
    arc = 2.0 * math.pi * radius * turns
    n = max(3, _pieces(arc, spacing) + 1)
    phi = np.linspace(0.0, 2.0 * math.pi * turns, n)
    # centre one radius to starboard; start on the circle moving along the heading
    along = radius * np.sin(phi)
    across = radius * (1.0 - np.cos(phi))
    dn, de = _rotate(along, across, heading)
    start = np.asarray(start_ned, dtype=float)
    return np.column_stack([start[0] + dn, start[1] + de, start[2] + depth_change * phi / (2.0 * math.pi * turns)])


def hermite(waypoints: np.ndarray, spacing: float) -> np.ndarray:
    """Cubic Hermite interpolation through the waypoints (Fossen 2011, 10.3), resampled every ``spacing``
    metres of chord; tangents by central differences (Catmull-Rom), so the path is C1 through each point."""
    w = np.asarray(waypoints, dtype=float)
    if len(w) < 3:
        return w.copy()
    tangents = np.empty_like(w)
    tangents[1:-1] = 0.5 * (w[2:] - w[:-2])
    tangents[0] = w[1] - w[0]
    tangents[-1] = w[-1] - w[-2]
    out = [w[0]]
    for i in range(len(w) - 1):
        p0, p1, m0, m1 = w[i], w[i + 1], tangents[i], tangents[i + 1]
        n = max(1, int(math.ceil(np.linalg.norm(p1 - p0) / spacing)))
        for s in np.linspace(0.0, 1.0, n + 1)[1:]:
            h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
            h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
            out.append(h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1)
    return np.array(out)


def line_and_arc(waypoints: np.ndarray, radius: float, spacing: float) -> np.ndarray:
    """Straight lines joined by circular arcs (Fossen 2011, 10.3.1): each corner becomes an arc of
    ``radius`` tangent to both legs (smaller where a leg is too short: the tangent points never pass
    a leg's midpoint), sampled every ``spacing`` metres. Depth varies linearly along each piece."""
    w = np.asarray(waypoints, dtype=float)
    if len(w) < 3:
        return w.copy()
    # tangent points per interior waypoint
    pieces = [w[0]]
    for i in range(1, len(w) - 1):
        a, b, c = w[i - 1], w[i], w[i + 1]
        u1 = (b - a)[:2] / np.linalg.norm((b - a)[:2])
        u2 = (c - b)[:2] / np.linalg.norm((c - b)[:2])
        turn = math.atan2(u1[0] * u2[1] - u1[1] * u2[0], float(u1 @ u2))
        if abs(turn) < 1e-6:
            pieces.append(b)
            continue
        half = math.tan(abs(turn) / 2.0)
        d = min(radius * half, 0.5 * np.linalg.norm((b - a)[:2]), 0.5 * np.linalg.norm((c - b)[:2]))
        rho = d / half
        p_in = b[:2] - d * u1
        centre = p_in + rho * np.sign(turn) * np.array([-u1[1], u1[0]])
        n = max(2, int(math.ceil(rho * abs(turn) / spacing)) + 1)
        phi0 = math.atan2(p_in[1] - centre[1], p_in[0] - centre[0])
        for phi in phi0 + np.sign(turn) * np.linspace(0.0, abs(turn), n):
            pieces.append(np.array([centre[0] + rho * math.cos(phi), centre[1] + rho * math.sin(phi), b[2]]))
    pieces.append(w[-1])
    # resample the straight parts every ``spacing`` metres (dropping repeated points)
    out = [pieces[0]]
    for p in pieces[1:]:
        q = out[-1]
        if np.linalg.norm(p - q) < 1e-9:
            continue
        n = max(1, int(math.ceil(np.linalg.norm(p[:2] - q[:2]) / spacing)))
        for s in np.linspace(0.0, 1.0, n + 1)[1:]:
            out.append(q + s * (p - q))
    return np.array(out)


def along_cross_track(p0: np.ndarray, p1: np.ndarray, position_ne: np.ndarray) -> tuple[float, float, float, float]:
    """(alpha_k [rad], along-track s [m], cross-track e [m], segment length [m]) of eq. 4.17 and 4.19."""
    alpha = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
    dx, dy = position_ne[0] - p0[0], position_ne[1] - p0[1]
    s = math.cos(alpha) * dx + math.sin(alpha) * dy
    e = -math.sin(alpha) * dx + math.cos(alpha) * dy
    return alpha, s, e, math.hypot(p1[0] - p0[0], p1[1] - p0[1])


def distance_to_path(points_ne: np.ndarray, path_ne: np.ndarray) -> np.ndarray:
    """Shortest horizontal distance [m] of each point to the polyline ``path_ne`` (n, 2)."""
    p = np.asarray(points_ne, dtype=float)[:, None, :]
    a = path_ne[:-1][None, :, :]
    b = path_ne[1:][None, :, :]
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-12), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.min(np.linalg.norm(p - closest, axis=2), axis=1)
