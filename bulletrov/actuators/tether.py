"""Tether: an elastic line from a fixed anchor (a clump weight, a TMS, a vessel's A-frame) to a point
on the vehicle. Slack it does nothing; taut it pulls the vehicle back along the line with
``T = stiffness (d - length) + damping * d_dot`` (never pushing: T >= 0), where d is the distance from
the anchor to the attachment point and d_dot its rate. The line's own weight and drag are left out.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

from bulletrov.actuators.base import Actuator
from bulletrov.fields import NonNegative, Positive, Strict, Vec3
from bulletrov.frames import cross, quat_to_rotation


class TetherParams(Strict):
    anchor_ned: Vec3 = Field(description="the line's fixed end, world NED [m]")
    attach_body: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0],
                              description="the line's end on the vehicle, body FRD from the CO [m]")
    length: Positive = Field(description="unstretched length [m]")
    stiffness: Positive = Field(description="axial stiffness EA / length [N/m]")
    damping: NonNegative = Field(0.0, description="axial damping while taut [N s/m]")


class Tether(Actuator):
    """An elastic tether (see the module docstring)."""

    type_name = "tether"
    Params = TetherParams

    def __init__(self, params: dict[str, Any], model: Any, mounts: dict[str, Any] | None = None) -> None:
        super().__init__(params, model, mounts)
        s = self.settings
        self.anchor = np.array(s.anchor_ned, dtype=float)
        self.r_body = np.array(s.attach_body, dtype=float)
        self.length, self.k, self.c = float(s.length), float(s.stiffness), float(s.damping)
        self.tension = 0.0  #: [N] at the last evaluation

    def wrench(self, x_ned: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
        r = quat_to_rotation(np.ascontiguousarray(x_ned[3:7]))
        point = x_ned[0:3] + r @ self.r_body
        line = point - self.anchor
        d = float(np.linalg.norm(line))
        out = np.zeros(6)
        if d <= self.length or d == 0.0:
            self.tension = 0.0
            return out
        u = line / d  # from the anchor to the vehicle
        v_point = r @ (x_ned[7:10] + cross(x_ned[10:13], self.r_body))  # NED
        self.tension = max(0.0, self.k * (d - self.length) + self.c * float(u @ v_point))
        f_body = r.T @ (-self.tension * u)
        out[0:3] = f_body
        out[3:6] = cross(self.r_body, f_body)
        return out
