"""IMU: specific force and angular rate in the sensor axes, with noise density and bias random walk."""

from __future__ import annotations

from typing import Any

import numpy as np

from bulletrov.frames import cross
from bulletrov.sensors.base import Output, Sensor, Truth


class ImuSensor(Sensor):
    """specific_force [m/s^2] = R_sb^T (R^T (a_ned - g_ned) + alpha x r + w x (w x r)) and angular_rate
    [rad/s] = R_sb^T w, at the mount point r in sensor axes. At rest and level: [0, 0, -g].

    Default noise (a MEMS-grade unit): accelerometer 0.002 m/s^2/sqrt(Hz) white, 5e-4 m/s^2/sqrt(s)
    bias random walk; gyro 1e-4 rad/s/sqrt(Hz), 1e-5 rad/s/sqrt(s).
    """

    type_name = "imu"
    outputs = (Output("specific_force", (3,), "m/s^2", "sensor"), Output("angular_rate", (3,), "rad/s", "sensor"))
    default_noise = {"specific_force": {"density": 0.002, "random_walk": 5e-4},
                     "angular_rate": {"density": 1e-4, "random_walk": 1e-5}}

    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        g_ned = np.array([0.0, 0.0, self.ctx.gravity])
        r = self.mount_position
        w = np.asarray(truth.w_frd)
        f_body = truth.r_ned_frd.T @ (truth.a_ned - g_ned) + cross(np.asarray(truth.alpha_frd), r) \
            + cross(w, cross(w, r))
        rs = self.r_body_sensor
        return {"specific_force": rs.T @ f_body, "angular_rate": rs.T @ w}, {"valid": True}
