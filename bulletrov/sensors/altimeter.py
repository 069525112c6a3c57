"""Altimeter: one acoustic beam along the sensor's z axis (straight down when mounted level)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import model_validator

from bulletrov.fields import KeyProblem, Number
from bulletrov.sensors.base import Output, Sensor, Truth
from bulletrov.sensors.config import SensorConfig


class AltimeterConfig(SensorConfig):
    max_range: Number = 100.0
    min_range: Number = 0.1

    @model_validator(mode="after")
    def _check(self) -> "AltimeterConfig":
        if not 0 <= self.min_range < self.max_range:
            raise KeyProblem("max_range", "needs 0 <= min_range < max_range")
        return self


class AltimeterSensor(Sensor):
    """altitude [m]: range along the beam to the first thing below; invalid beyond max_range."""

    type_name = "altimeter"
    Config = AltimeterConfig
    outputs = (Output("altitude", (1,), "m", "none"),)
    default_noise = {"altitude": {"std": 0.01, "quantization": 0.001}}

    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        origin = truth.point_ned(self.mount_position)
        d = truth.r_ned_frd @ self.r_body_sensor @ np.array([0.0, 0.0, 1.0])
        r = float(self.ctx.raycast(origin[None, :], d[None, :], float(self.cfg.max_range))[0])  # type: ignore[attr-defined]
        valid = math.isfinite(r) and r >= self.cfg.min_range  # type: ignore[attr-defined]
        return {"altitude": np.array([r if valid else math.nan])}, {"valid": valid}
