"""Pose sensor: CO position and attitude, from the engine's native frames through the NED modifier.

On the Bullet engine the pose is read in ENU/FLU and converted by :mod:`bulletrov.modifiers.ned`
(MORSE's pose sensor + its modifier, with the angles done right); the reference engine is NED already.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bulletrov.frames import euler_from_quat
from bulletrov.modifiers.ned import pose_to_ned
from bulletrov.sensors.base import Output, Sensor, Truth


class PoseSensor(Sensor):
    """position [m] NED of the mount point, attitude quaternion (w, x, y, z) and zyx Euler angles [rad]."""

    type_name = "pose"
    outputs = (Output("position", (3,), "m", "ned"), Output("orientation", (4,), "1", "ned"),
               Output("euler", (3,), "rad", "ned"))
    angles = ("euler",)
    default_noise = {"position": {"std": 0.0}, "euler": {"std": 0.0}}

    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        if self.ctx.state_enu is not None:
            x_enu = self.ctx.state_enu()
            p, q = pose_to_ned(x_enu[0:3], x_enu[3:7])
            p = p + truth.r_ned_frd @ self.mount_position
        else:
            p, q = truth.point_ned(self.mount_position), np.asarray(truth.q_ned_frd, dtype=float)
        return {"position": p, "orientation": q, "euler": euler_from_quat(q)}, {"valid": True}
