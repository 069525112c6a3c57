"""USBL position fix: the mount point's NED position from a transceiver, with range-dependent noise."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

from bulletrov.fields import NonNegative, Number, Positive, Vec3
from bulletrov.modifiers.noise import GaussianNoise
from bulletrov.sensors.base import Output, Sensor, Truth
from bulletrov.sensors.config import SensorConfig


class UsblConfig(SensorConfig):
    rate: Number = 1.0
    transceiver_ned: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    std_base: NonNegative = Field(0.05, description="position noise std at zero range [m]")
    std_per_range: NonNegative = Field(0.01, description="added std per metre of slant range (1% of range)")
    max_range: Positive = 1000.0


class UsblSensor(Sensor):
    """position [m] NED and slant range [m] from the transceiver; std = std_base + std_per_range range."""

    type_name = "usbl"
    Config = UsblConfig
    outputs = (Output("position", (3,), "m", "ned"), Output("range", (1,), "m", "none"))
    default_noise = {"range": {"std": 0.0}}

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._position_noise = next(m for m in self._chains["position"] if isinstance(m, GaussianNoise))
        self._std0 = self._position_noise.std.copy()  # a configured noise.position.std adds to the range law

    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        cfg = self.cfg
        p = truth.point_ned(self.mount_position)
        rng = float(np.linalg.norm(p - np.array(cfg.transceiver_ned)))  # type: ignore[attr-defined]
        self._position_noise.std[:] = self._std0 + cfg.std_base + cfg.std_per_range * rng  # type: ignore[attr-defined]
        return {"position": p, "range": np.array([rng])}, {"valid": rng <= cfg.max_range}  # type: ignore[attr-defined]
