"""Layout of the 13-element vehicle state array shared by engines, actuators and recorders.

``[p(3), q(4, w x y z), nu(6)]`` of the CO. In world NED / body FRD (``x_ned``) it is the user-facing
state; engines that work in ENU / FLU (Bullet) hold the same layout in those frames (``x_enu``).
"""

from __future__ import annotations

import math

import numpy as np

from bulletrov._jit import ahead, kernel
from bulletrov.frames import quat_from_euler, quat_to_rotation
from bulletrov.smallmat import matvec

P = slice(0, 3)  #: position of the CO in the world [m]
Q = slice(3, 7)  #: attitude quaternion body -> world (w, x, y, z)
V = slice(7, 10)  #: linear velocity of the CO, body frame [m/s]
W = slice(10, 13)  #: angular velocity, body frame [rad/s]
NU = slice(7, 13)  #: generalised body velocity nu = [u, v, w, p, q, r]
SIZE = 13


def make_state(position_ned: np.ndarray, euler_rad: np.ndarray, velocity_body: np.ndarray) -> np.ndarray:
    """A NED/FRD state from a CO position, zyx Euler angles [rad] and body velocities."""
    x = np.zeros(SIZE)
    x[P] = position_ned
    x[Q] = quat_from_euler(float(euler_rad[0]), float(euler_rad[1]), float(euler_rad[2]))
    x[NU] = velocity_body
    return x


@kernel
def velocity_ned(x_ned: np.ndarray) -> np.ndarray:
    """[CO velocity in world NED (3), angular velocity body FRD (3)] of a NED/FRD 13-state."""
    out = np.empty(6)
    out[0:3] = matvec(quat_to_rotation(x_ned[3:7]), x_ned[7:10])
    out[3:6] = x_ned[10:13]
    return out


@kernel
def finite_difference_acceleration(x_ned: np.ndarray, previous: np.ndarray, dt: float, update: bool,
                                   out: np.ndarray) -> None:
    """Acceleration over the last step: out = [CO acceleration NED (3) [m/s^2], angular acceleration
    FRD (3) [rad/s^2]] from ``previous`` (:func:`velocity_ned` one step earlier); ``update`` stores the
    current velocities in ``previous``."""
    now = velocity_ned(x_ned)
    for i in range(6):
        out[i] = (now[i] - previous[i]) / dt
    if update:
        previous[:] = now


@kernel
def first_unphysical_row(x: np.ndarray, max_distance: float, max_speed: float, max_rate: float) -> int:
    """Index of the first of the 13-states ``x`` (rows, 13) that is non-finite or has a position
    component beyond ``max_distance`` [m], a velocity component beyond ``max_speed`` [m/s] or a rate
    beyond ``max_rate`` [rad/s]; -1 when every row is physical."""
    for i in range(x.shape[0]):
        for j in range(13):
            v = x[i, j]
            if not math.isfinite(v):
                return i
            a = abs(v)
            if (j < 3 and a > max_distance) or (7 <= j < 10 and a > max_speed) or (j >= 10 and a > max_rate):
                return i
    return -1


# a run checks every block (a slice of its rows) and its last row (contiguous): compiled before the loop
ahead(first_unphysical_row, np.zeros((2, 14))[:, 0:13], 1.0, 1.0, 1.0)
ahead(first_unphysical_row, np.zeros((1, 13)), 1.0, 1.0, 1.0)
