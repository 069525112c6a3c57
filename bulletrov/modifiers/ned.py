"""ENU/FLU -> NED/FRD modifiers (the MORSE modifier idea, with the angle conversion done right).

MORSE's SFU->FSD angle modifier swapped roll and yaw; here attitude converts through quaternions
(:func:`bulletrov.frames.quat_ned_frd_from_enu_flu`), so yaw_NED = pi/2 - yaw_ENU and roll/pitch follow
the FLU->FRD axis flip for any attitude.
"""

from __future__ import annotations

import numpy as np

from bulletrov._jit import kernel
from bulletrov.frames import enu_to_ned, flu_to_frd, frd_to_flu, ned_to_enu, quat_enu_flu_from_ned_frd, \
    quat_ned_frd_from_enu_flu


@kernel
def state_ned_from_enu(x_enu: np.ndarray) -> np.ndarray:
    """13-state in world ENU / body FLU -> world NED / body FRD (see :mod:`bulletrov.state`)."""
    x = np.empty(13)
    x[0:3] = enu_to_ned(x_enu[0:3])
    x[3:7] = quat_ned_frd_from_enu_flu(x_enu[3:7])
    x[7:10] = flu_to_frd(x_enu[7:10])
    x[10:13] = flu_to_frd(x_enu[10:13])
    return x


@kernel
def state_enu_from_ned(x_ned: np.ndarray) -> np.ndarray:
    """13-state in world NED / body FRD -> world ENU / body FLU."""
    x = np.empty(13)
    x[0:3] = ned_to_enu(x_ned[0:3])
    x[3:7] = quat_enu_flu_from_ned_frd(x_ned[3:7])
    x[7:10] = frd_to_flu(x_ned[7:10])
    x[10:13] = frd_to_flu(x_ned[10:13])
    return x


def pose_to_ned(position_enu: np.ndarray, q_enu_flu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pose sensor modifier: CO position ENU -> NED, attitude FLU-in-ENU -> FRD-in-NED."""
    return enu_to_ned(position_enu), quat_ned_frd_from_enu_flu(q_enu_flu)


def velocity_to_frd(v_flu: np.ndarray, omega_flu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity sensor modifier: body linear and angular velocity FLU -> FRD."""
    return flu_to_frd(v_flu), flu_to_frd(omega_flu)
