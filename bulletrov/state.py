"""Layout of the 13-element vehicle state array shared by engines, actuators and recorders.

``[p(3), q(4, w x y z), nu(6)]`` of the CO. In world NED / body FRD (``x_ned``) it is the user-facing
state; engines that work in ENU / FLU (Bullet) hold the same layout in those frames (``x_enu``).
"""

from __future__ import annotations

import numpy as np

from bulletrov.frames import quat_from_euler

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
