"""Depth / pressure sensor: depth of its mount point below the surface and the absolute pressure."""

from __future__ import annotations

from typing import Any

import numpy as np

from bulletrov.sensors.base import Output, Sensor, Truth

ATMOSPHERE = 101325.0  #: Pa at the sea surface


class DepthSensor(Sensor):
    """depth [m] (positive down) and pressure [Pa] = p_atm + rho g depth at the mount point."""

    type_name = "depth"
    outputs = (Output("depth", (1,), "m", "ned"), Output("pressure", (1,), "Pa", "none"))
    default_noise = {"depth": {"std": 0.01}, "pressure": {"std": 100.0}}

    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        d = float(truth.point_ned(self.mount_position)[2])
        p = ATMOSPHERE + self.ctx.water_density * self.ctx.gravity * d
        return {"depth": np.array([d]), "pressure": np.array([p])}, {"valid": True}
