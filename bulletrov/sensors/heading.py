"""Heading reference (AHRS / compass): roll, pitch and heading of the sensor axes in NED."""

from __future__ import annotations

from typing import Any

import numpy as np

from bulletrov.frames import euler_from_quat, rotation_to_quat
from bulletrov.sensors.base import Output, Sensor, Truth


class HeadingSensor(Sensor):
    """attitude [rad]: zyx Euler angles (roll, pitch, heading) of the sensor axes; noise wraps."""

    type_name = "heading"
    outputs = (Output("attitude", (3,), "rad", "ned"),)
    angles = ("attitude",)
    default_noise = {"attitude": {"std": [0.0017, 0.0017, 0.0087]}}  # 0.1, 0.1, 0.5 deg

    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        r = truth.r_ned_frd @ self.r_body_sensor
        return {"attitude": euler_from_quat(rotation_to_quat(np.ascontiguousarray(r)))}, {"valid": True}
