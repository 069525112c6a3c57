"""Frame conventions and conversions (pure functions).

bulletrov's user-facing frames are world NED (north, east, down; origin at the sea surface) and body FRD
(forward, starboard, down) at the vehicle's CO. PyBullet works in world ENU and body FLU (REP-103).
Conversions between the two live here and in :mod:`bulletrov.modifiers.ned`; nowhere else.

Quaternions are scalar-first ``(w, x, y, z)`` unit quaternions (Fossen's ``[eta, eps1, eps2, eps3]``);
``q_a_b`` rotates vectors from frame b to frame a (``v_a = R(q_a_b) v_b``). PyBullet's scalar-last
quaternions are converted with :func:`quat_from_xyzw` / :func:`quat_to_xyzw`. Euler angles are the
zyx convention (roll, pitch, yaw) of Fossen (2011), in radians.
"""

from __future__ import annotations

import math

import numpy as np

from bulletrov._jit import inline_kernel, kernel

SQRT_HALF = math.sqrt(0.5)

#: Rotation of ENU vectors into NED (and back: the matrix is its own inverse).
R_NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: Rotation of FRD vectors into FLU (and back).
R_FLU_FRD = np.diag([1.0, -1.0, -1.0])
#: q_flu_frd: a half turn about x.
Q_FLU_FRD = np.array([0.0, 1.0, 0.0, 0.0])


@kernel
def skew(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix S(a) with S(a) b = a x b (thesis eq. D.2)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@kernel
def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of 3-vectors (a plain expression: several times faster than np.cross in compiled code)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@kernel
def enu_to_ned(v_enu: np.ndarray) -> np.ndarray:
    """World vector ENU -> NED (position, velocity, force: any world-frame 3-vector)."""
    return np.array([v_enu[1], v_enu[0], -v_enu[2]])


ned_to_enu = enu_to_ned  #: world vector NED -> ENU (the same swap: it is its own inverse)


@kernel
def flu_to_frd(v_flu: np.ndarray) -> np.ndarray:
    """Body vector FLU -> FRD (linear or angular velocity, force, moment)."""
    return np.array([v_flu[0], -v_flu[1], -v_flu[2]])


frd_to_flu = flu_to_frd  #: body vector FRD -> FLU (the same flip)


@kernel
def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a (x) b of scalar-first quaternions."""
    aw, ax, ay, az = a[0], a[1], a[2], a[3]
    bw, bx, by, bz = b[0], b[1], b[2], b[3]
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


@kernel
def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion)."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


@kernel
def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternion with non-negative scalar part (a canonical sign)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    s = 1.0 / n if q[0] >= 0.0 else -1.0 / n
    return np.array([q[0] * s, q[1] * s, q[2] * s, q[3] * s])


@kernel
def quat_to_rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrix R(q) (Fossen 2011 eq. 2.72) of a unit quaternion."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    return np.array([[1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
                     [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
                     [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)]])


@kernel
def rotation_to_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (scalar part >= 0) of a rotation matrix (Shepperd's method)."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > max(r[0, 0], r[1, 1], r[2, 2]):
        s = 2.0 * math.sqrt(1.0 + tr)
        q = np.array([0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s])
    elif r[0, 0] >= r[1, 1] and r[0, 0] >= r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = np.array([(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s])
    elif r[1, 1] >= r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = np.array([(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s])
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = np.array([(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s])
    return quat_normalize(q)


@kernel
def quat_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Quaternion of zyx Euler angles (rad): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return quat_normalize(np.array([cr * cp * cy + sr * sp * sy,
                                    sr * cp * cy - cr * sp * sy,
                                    cr * sp * cy + sr * cp * sy,
                                    cr * cp * sy - sr * sp * cy]))


@kernel
def rotation_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) of zyx Euler angles (Fossen 2011 eq. 2.18), body to world."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, -sy * cr + cy * sp * sr, sy * sr + cy * cr * sp],
                     [sy * cp, cy * cr + sr * sp * sy, -cy * sr + sp * sy * cr],
                     [-sp, cp * sr, cp * cr]])


@kernel
def euler_rate_matrix(roll: float, pitch: float) -> np.ndarray:
    """T(Theta) of Theta_dot = T omega_body for zyx Euler angles (Fossen 2011 eq. 2.29); singular at
    pitch = +-90 deg."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, tp = math.cos(pitch), math.tan(pitch)
    return np.array([[1.0, sr * tp, cr * tp], [0.0, cr, -sr], [0.0, sr / cp, cr / cp]])


@kernel
def euler_from_quat(q: np.ndarray) -> np.ndarray:
    """zyx Euler angles (roll, pitch, yaw) in rad of a unit quaternion; yaw and roll in (-pi, pi]."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    roll = math.atan2(2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - x * z)
    s = min(1.0, max(-1.0, s))
    pitch = math.asin(s)
    yaw = math.atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


@kernel
def euler_from_quats(q: np.ndarray) -> np.ndarray:
    """(n, 3) zyx Euler angles [rad] of (n, 4) quaternions (w x y z), row by row as :func:`euler_from_quat`."""
    out = np.empty((q.shape[0], 3))
    for i in range(q.shape[0]):
        out[i] = euler_from_quat(q[i].copy())
    return out


@kernel
def quat_ned_frd_from_enu_flu(q_enu_flu: np.ndarray) -> np.ndarray:
    """Attitude of body FRD in world NED from the attitude of body FLU in world ENU."""
    q_ned_enu = np.array([0.0, SQRT_HALF, SQRT_HALF, 0.0])
    q_flu_frd = np.array([0.0, 1.0, 0.0, 0.0])
    return quat_normalize(quat_multiply(quat_multiply(q_ned_enu, q_enu_flu), q_flu_frd))


#: attitude of body FLU in world ENU from that of body FRD in world NED: the same product (q_enu_ned =
#: q_ned_enu and q_frd_flu = q_flu_frd, each a half turn)
quat_enu_flu_from_ned_frd = quat_ned_frd_from_enu_flu


@kernel
def quat_from_xyzw(q_xyzw: np.ndarray) -> np.ndarray:
    """PyBullet scalar-last quaternion -> scalar-first."""
    return np.array([q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]])


@kernel
def quat_to_xyzw(q: np.ndarray) -> np.ndarray:
    """Scalar-first quaternion -> PyBullet scalar-last."""
    return np.array([q[1], q[2], q[3], q[0]])


@kernel
def quat_kinematics(q: np.ndarray, omega_body: np.ndarray) -> np.ndarray:
    """Quaternion rate q_dot = T_q(q) omega = 0.5 q (x) [0, omega] (Fossen 2011 eq. 2.82)."""
    return 0.5 * quat_multiply(q, np.array([0.0, omega_body[0], omega_body[1], omega_body[2]]))


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi]. Python's float ``%`` (an exact fmod, then + 2 pi below zero; numba
    does the same) gives the same bits compiled and interpreted, unlike atan2(sin, cos), whose
    vectorised NumPy versions round differently from the C library's."""
    w = (a + math.pi) % (2.0 * math.pi)
    if w <= 0.0:
        w += 2.0 * math.pi
    return w - math.pi


_wrap_angle = inline_kernel(wrap_angle)  # the same function, for the kernels


@kernel
def wrap_angles(a: np.ndarray) -> np.ndarray:
    """Angles (1-D) wrapped to (-pi, pi] element-wise, as :func:`wrap_angle`."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = _wrap_angle(a[i])
    return out
