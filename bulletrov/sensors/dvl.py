"""DVL: four-beam bottom track by ray casts against the world.

Beams in a Janus "x" layout: ``beam_angle_deg`` from the sensor's z axis, at azimuths 45, 135, 225 and
315 deg. A beam is valid when it meets the bottom (seabed or any obstacle) between ``min_range`` and
``max_range``. With at least three valid beams the DVL reports the velocity over ground of its mount
point in sensor axes and the altitude (mean vertical component of the valid beam ranges).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import model_validator

from bulletrov.fields import KeyProblem, Number
from bulletrov.sensors.base import Output, Sensor, Truth
from bulletrov.sensors.config import SensorConfig


class DvlConfig(SensorConfig):
    beam_angle_deg: Number = 30.0
    max_range: Number = 50.0
    min_range: Number = 0.3

    @model_validator(mode="after")
    def _check(self) -> "DvlConfig":
        if not 0 < self.beam_angle_deg < 80:
            raise KeyProblem("beam_angle_deg", "must be in (0, 80) deg")
        if not 0 <= self.min_range < self.max_range:
            raise KeyProblem("max_range", "needs 0 <= min_range < max_range")
        return self


def beam_directions(beam_angle_deg: float) -> np.ndarray:
    """(4, 3) unit beam directions in sensor axes (z towards the bottom)."""
    a = math.radians(beam_angle_deg)
    return np.array([[math.sin(a) * math.cos(az), math.sin(a) * math.sin(az), math.cos(a)]
                     for az in np.radians([45.0, 135.0, 225.0, 315.0])])


class DvlSensor(Sensor):
    """velocity [m/s] over ground (bottom track, sensor axes), water_velocity [m/s] through the water
    layer (water track, sensor axes: always available, the current taken out), altitude [m], per-beam
    range [m]; ``beam_valid`` per beam."""

    type_name = "dvl"
    Config = DvlConfig
    outputs = (Output("velocity", (3,), "m/s", "sensor"), Output("water_velocity", (3,), "m/s", "sensor"),
               Output("altitude", (1,), "m", "none"), Output("range", (4,), "m", "none"))
    validity = {"beam_valid": 4}
    default_noise = {"velocity": {"std": 0.003}, "water_velocity": {"std": 0.01}, "altitude": {"std": 0.02},
                     "range": {"std": 0.02}}

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.beams_sensor = beam_directions(float(self.cfg.beam_angle_deg))  # type: ignore[attr-defined]

    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        cfg = self.cfg
        origin = truth.point_ned(self.mount_position)
        dirs_ned = (truth.r_ned_frd @ self.r_body_sensor @ self.beams_sensor.T).T
        ranges = self.ctx.raycast(np.tile(origin, (4, 1)), dirs_ned, float(cfg.max_range))  # type: ignore[attr-defined]
        ok = np.isfinite(ranges) & (ranges >= cfg.min_range)  # type: ignore[attr-defined]
        valid = int(ok.sum()) >= 3
        v_sensor = self.r_body_sensor.T @ truth.point_velocity_frd(self.mount_position)
        # altitude: vertical (sensor z) component of the valid beams, averaged
        alt = float(np.mean(ranges[ok] * self.beams_sensor[ok, 2])) if ok.any() else math.nan
        rng = np.where(ok, ranges, math.nan)
        v_water = self.r_body_sensor.T @ truth.point_water_velocity_frd(self.mount_position)
        return ({"velocity": v_sensor if valid else np.full(3, math.nan), "water_velocity": v_water,
                 "altitude": np.array([alt]), "range": rng}, {"valid": valid, "beam_valid": ok})
