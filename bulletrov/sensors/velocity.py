"""Velocity sensor: body linear and angular velocity, from the engine's native frames through FLU->FRD."""

from __future__ import annotations

from typing import Any

import numpy as np

from bulletrov.modifiers.ned import velocity_to_frd
from bulletrov.sensors.base import Output, Sensor, Truth


class VelocitySensor(Sensor):
    """linear [m/s] (of the mount point) and angular [rad/s] velocity in body FRD."""

    type_name = "velocity"
    outputs = (Output("linear", (3,), "m/s", "frd"), Output("angular", (3,), "rad/s", "frd"))

    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        if self.ctx.state_enu is not None:
            x_enu = self.ctx.state_enu()
            v, w = velocity_to_frd(x_enu[7:10], x_enu[10:13])
        else:
            v, w = np.asarray(truth.v_frd, dtype=float), np.asarray(truth.w_frd, dtype=float)
        return {"linear": v + np.cross(w, self.mount_position), "angular": w}, {"valid": True}
