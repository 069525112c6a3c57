"""USBL position fix: the mount point's NED position from a transceiver, with range-dependent noise."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, Number, Vec3
from bulletrov.modifiers.noise import GaussianNoise
from bulletrov.sensors.base import Output, Sensor, Truth
from bulletrov.sensors.config import SensorConfig


class UsblConfig(SensorConfig):
    rate: Number = 1.0
    transceiver_ned: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    std_base: Number = Field(0.05, description="position noise std at zero range [m]")
    std_per_range: Number = Field(0.01, description="added std per metre of slant range (1% of range)")
    max_range: Number = 1000.0

    @model_validator(mode="after")
    def _check(self) -> "UsblConfig":
        if self.std_base < 0 or self.std_per_range < 0:
            raise KeyProblem("std_per_range", "must not be negative")
        if self.max_range <= 0:
            raise KeyProblem("max_range", "must be positive")
        return self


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
