"""Pose sensor: CO position and attitude (MORSE's pose sensor + the ENU->NED modifier)."""

from __future__ import annotations

import numpy as np

from bulletrov.engines.base import Engine
from bulletrov.frames import euler_from_quat
from bulletrov.modifiers.ned import pose_to_ned
from bulletrov.sensors.base import Output, Sensor


def pose_enu_to_ned(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Modifier: position ENU -> NED, attitude FLU-in-ENU -> FRD-in-NED, zyx Euler angles added."""
    p, q = pose_to_ned(values["position"], values["orientation"])
    return {"position": p, "orientation": q, "euler": euler_from_quat(q)}


def add_euler(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Modifier for engines that are NED already: zyx Euler angles from the quaternion."""
    return dict(values, euler=euler_from_quat(values["orientation"]))


class PoseSensor(Sensor):
    """Position of the CO [m] in world NED, attitude quaternion (w, x, y, z) and zyx Euler angles [rad]."""

    outputs = (Output("position", (3,), "m", "ned"), Output("orientation", (4,), "1", "ned"),
               Output("euler", (3,), "rad", "ned"))

    def __init__(self, engine: Engine, rate: float | None = None) -> None:
        native_enu = hasattr(engine, "state_enu")
        super().__init__(rate, [pose_enu_to_ned if native_enu else add_euler])

    def read(self, engine: Engine) -> dict[str, np.ndarray]:
        x = engine.state_enu() if hasattr(engine, "state_enu") else engine.state_ned()  # type: ignore[attr-defined]
        return {"position": x[0:3].copy(), "orientation": x[3:7].copy()}
