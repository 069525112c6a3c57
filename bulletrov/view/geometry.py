"""Pure geometry of the 3D view (NumPy only: no viser, no PyBullet, no files).

The viewer's frame is **world ENU** (x east, y north, z up; origin at the sea surface above the world's
NED origin), because viser draws a Z-up world. A vehicle's body is drawn in **FLU** (x forward, y left,
z up), the frame its URDF geometry is written in. The conversions, for a point and for an attitude::

    p_view = R_VIEW_NED p_ned             (east, north, -down)
    q_view_flu = q_ENU_NED * q_ned_frd * q_FRD_FLU

so "down" in the world file and the CSVs (positive depth) is -z on screen, a vehicle at 19 m depth is
drawn 19 m below the water surface (z = 0), and a vehicle heading east (yaw_NED = 90 deg) points along
+x. Cameras are drawn in OpenCV axes (x right, y down, z along the view), as viser's frustums are.
"""

from __future__ import annotations

import math

import numpy as np

#: viewer (ENU) from world NED: swaps north and east, flips down
R_VIEW_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: body FLU from body FRD (and back: it is its own inverse)
R_FLU_FRD = np.diag([1.0, -1.0, -1.0])
#: a sensor mount's axes (x along the view, y right, z down in the image) from OpenCV camera axes
#: (x right, y down, z along the view)
R_MOUNT_CV = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])

_H = math.sqrt(0.5)
_Q_ENU_NED = np.array([0.0, _H, _H, 0.0])  # w x y z: 180 deg about (1, 1, 0)/sqrt(2)
_Q_FRD_FLU = np.array([0.0, 1.0, 0.0, 0.0])  # 180 deg about x


def viewer_from_ned(p_ned: np.ndarray) -> np.ndarray:
    """Points [m] in world NED, shape (..., 3), in the viewer's frame (ENU)."""
    p = np.asarray(p_ned, dtype=float)
    return np.stack([p[..., 1], p[..., 0], -p[..., 2]], axis=-1)


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of (..., 4) quaternions (w, x, y, z)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_viewer_from_ned_frd(q_ned_frd: np.ndarray) -> np.ndarray:
    """Attitudes of body FRD in world NED (w, x, y z; shape (..., 4)) as body FLU in the viewer's ENU,
    normalised, with w >= 0."""
    q = np.asarray(q_ned_frd, dtype=float)
    out = _qmul(_qmul(np.broadcast_to(_Q_ENU_NED, q.shape), q), np.broadcast_to(_Q_FRD_FLU, q.shape))
    out = out / np.linalg.norm(out, axis=-1, keepdims=True)
    return np.where(out[..., :1] < 0, -out, out)


def rotation_from_euler_deg(euler_deg: np.ndarray | list[float]) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) of zyx Euler angles [deg] (a mount's axes in its body's)."""
    r, p, y = np.radians(np.asarray(euler_deg, dtype=float))
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotation_to_wxyz(r: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z; w >= 0) of a rotation matrix."""
    m = np.asarray(r, dtype=float)
    t = np.trace(m)
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = np.empty(4)
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def mount_pose_flu(position_frd: np.ndarray | list[float], euler_deg: np.ndarray | list[float]
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(position [m] in body FLU, quaternion w x y z of the OpenCV camera axes in body FLU) of a sensor
    mount given as the vehicle file gives it (position in body FRD, zyx Euler angles [deg] of its axes)."""
    p = R_FLU_FRD @ np.asarray(position_frd, dtype=float)
    r = R_FLU_FRD @ rotation_from_euler_deg(euler_deg) @ R_MOUNT_CV
    return p, rotation_to_wxyz(r)


def terrain_mesh(depths: np.ndarray, north_max: float, east_min: float, resolution: float,
                 max_cells: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """The bottom of a heightmap as a triangle mesh in the viewer's frame.

    ``depths`` [m, positive down] has rows from north to south and columns from west to east, row 0 at
    ``north_max`` and column 0 at ``east_min``, ``resolution`` metres apart (as
    :class:`bulletrov.world.seabed.Seabed` holds it). A map larger than ``max_cells`` cells a side is
    subsampled (its last row and column kept, so the mesh spans the whole map). Returns (vertices
    (n, 3) float32 ENU [m], faces (m, 3) int32), counter-clockwise seen from above (normals up).
    """
    d = np.asarray(depths, dtype=float)
    rows, cols = d.shape
    step = max(1, math.ceil((max(rows, cols) - 1) / max_cells))
    ii = np.unique(np.r_[np.arange(0, rows, step), rows - 1])
    jj = np.unique(np.r_[np.arange(0, cols, step), cols - 1])
    north = north_max - ii * resolution
    east = east_min + jj * resolution
    nn, ee = np.meshgrid(north, east, indexing="ij")
    verts = np.column_stack([ee.ravel(), nn.ravel(), -d[np.ix_(ii, jj)].ravel()]).astype(np.float32)
    r, c = len(ii), len(jj)
    i, j = np.meshgrid(np.arange(r - 1), np.arange(c - 1), indexing="ij")
    a = (i * c + j).ravel()
    # rows run north -> south (y falling), columns west -> east (x rising): a, a+c, a+c+1 and a, a+c+1,
    # a+1 turn counter-clockwise seen from +z
    faces = np.concatenate([np.stack([a, a + c, a + c + 1], 1), np.stack([a, a + c + 1, a + 1], 1)])
    return verts, faces.astype(np.int32)


def flat_bottom_mesh(depth: float, bounds_ne: tuple[tuple[float, float], tuple[float, float]]
                     ) -> tuple[np.ndarray, np.ndarray]:
    """A flat bottom at ``depth`` [m] over ((north_min, east_min), (north_max, east_max)) as two
    triangles in the viewer's frame, facing up."""
    (n0, e0), (n1, e1) = bounds_ne
    z = -float(depth)
    verts = np.array([[e0, n0, z], [e1, n0, z], [e1, n1, z], [e0, n1, z]], dtype=np.float32)
    return verts, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)


def transform_points(points: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """``rotation @ p + translation`` for each row p of ``points`` (n, 3)."""
    return np.asarray(points, dtype=float) @ np.asarray(rotation, dtype=float).T + np.asarray(translation, dtype=float)


def polyline_segments(points: np.ndarray) -> np.ndarray:
    """A polyline (n, 3) as line segments (n - 1, 2, 3), as viser's line segments take it."""
    p = np.asarray(points, dtype=np.float32)
    if len(p) < 2:
        return np.zeros((0, 2, 3), dtype=np.float32)
    return np.stack([p[:-1], p[1:]], axis=1)


def subsample_indices(n: int, max_points: int) -> np.ndarray:
    """At most ``max_points`` indices of ``n`` samples, evenly spaced, the first and the last included."""
    if n <= max_points:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max_points)).astype(int))


def nearest_index(times: np.ndarray, t: float) -> int:
    """Index of the sample of ``times`` (sorted, non-empty) nearest ``t`` (the earlier one on a tie)."""
    k = int(np.searchsorted(times, t))
    if k <= 0:
        return 0
    if k >= len(times):
        return len(times) - 1
    return k - 1 if t - times[k - 1] <= times[k] - t else k


def latest_index(times: np.ndarray, t: float) -> int:
    """Index of the last sample of ``times`` (sorted) at or before ``t``; -1 when none is."""
    return int(np.searchsorted(times, t, side="right")) - 1


def heading_deg(yaw_rad: float, decimals: int = 1) -> float:
    """A NED yaw [rad] as a compass heading [deg] in [0, 360), rounded to ``decimals`` (so that a yaw a
    hair below 0 reads 0, not 360)."""
    h = round(math.degrees(yaw_rad) % 360.0, decimals)
    return 0.0 if h >= 360.0 else h


def fan_outline(fov_deg: float, range_min: float, range_max: float, arc_points: int = 33) -> np.ndarray:
    """The outline of a sonar's horizontal fan in its mount's axes (x along the centre beam, y right,
    z down; the fan in z = 0), as a closed polyline (k, 3) [m]: far arc, near arc, back to the start."""
    half = math.radians(fov_deg) / 2.0
    a = np.linspace(-half, half, arc_points)
    far = np.column_stack([range_max * np.cos(a), range_max * np.sin(a), np.zeros_like(a)])
    near = np.column_stack([range_min * np.cos(a), range_min * np.sin(a), np.zeros_like(a)])[::-1]
    return np.vstack([far, near, far[:1]])


def euler_from_wxyz(q: np.ndarray) -> np.ndarray:
    """zyx Euler angles (roll, pitch, yaw) [rad] of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(c) for c in q)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([roll, pitch, yaw])
