"""Velocity sensor: body linear and angular velocity of the CO (MORSE's velocity sensor + FLU->FRD)."""

from __future__ import annotations

import numpy as np

from bulletrov.engines.base import Engine
from bulletrov.modifiers.ned import velocity_to_frd
from bulletrov.sensors.base import Output, Sensor


def velocity_flu_to_frd(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Modifier: body velocities FLU -> FRD."""
    v, w = velocity_to_frd(values["linear"], values["angular"])
    return {"linear": v, "angular": w}


class VelocitySensor(Sensor):
    """Linear [m/s] and angular [rad/s] velocity of the CO in body FRD."""

    outputs = (Output("linear", (3,), "m/s", "frd"), Output("angular", (3,), "rad/s", "frd"))

    def __init__(self, engine: Engine, rate: float | None = None) -> None:
        super().__init__(rate, [velocity_flu_to_frd] if hasattr(engine, "state_enu") else [])

    def read(self, engine: Engine) -> dict[str, np.ndarray]:
        x = engine.state_enu() if hasattr(engine, "state_enu") else engine.state_ned()  # type: ignore[attr-defined]
        return {"linear": x[7:10].copy(), "angular": x[10:13].copy()}
