"""Formations of several vehicles: a follower keeps a station relative to another vehicle.

:class:`FollowController` is the DP controller (eq. 4.24) with a moving setpoint: the leader's
position plus an ``offset`` in the leader's heading frame (forward, starboard, down), the leader's
heading, and the leader's velocity as the reference of the damping term (so a steady leader is
followed without the lag ``Kd v / Kp`` a DP on a fixed setpoint would have). The leader is another
vehicle of the scenario (``leader: rov1`` reads ``/rov1/nav/truth``; ``inputs: {leader: TOPIC}`` takes any
NavState topic, e.g. the leader's position as an acoustic link would report it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from bulletrov.control.controllers import DpController
from bulletrov.control.module import ModuleContext, NavState
from bulletrov.control.params import DpParams
from bulletrov.fields import Vec3
from bulletrov.frames import rotation_from_euler

_rotation = getattr(rotation_from_euler, "py_func", rotation_from_euler)  # plain NumPy: no compile for 3x3


def station_behind(leader: NavState, offset_frd: np.ndarray) -> np.ndarray:
    """The point ``offset_frd`` (forward, starboard, down [m] in the leader's heading frame) from the
    leader's position, NED [m]."""
    c, s = math.cos(leader.yaw), math.sin(leader.yaw)
    f, r, d = (float(v) for v in offset_frd)
    return np.asarray(leader.p_ned, dtype=float) + np.array([c * f - s * r, s * f + c * r, d])


def velocity_in_heading_frame(leader: NavState, yaw: float) -> np.ndarray:
    """The leader's velocity over ground (u, v, w) in the frame of heading ``yaw`` [rad], and its yaw rate."""
    roll, pitch, psi = (float(a) for a in leader.euler)
    v_ned = _rotation(roll, pitch, psi) @ np.asarray(leader.nu[:3], dtype=float)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v_ned[0] + s * v_ned[1], -s * v_ned[0] + c * v_ned[1], v_ned[2], float(leader.nu[5])])


class FollowParams(DpParams):
    leader: str = Field(description="the vehicle to follow (its nav/truth), by name")
    offset: Vec3 = Field(default_factory=lambda: [-5.0, 0.0, 0.0],
                         description="station in the leader's heading frame: forward, starboard, down [m]")
    feedforward: bool = Field(True, description="damp towards the leader's velocity (else towards rest)")


class FollowController(DpController):
    """Station keeping on a point moving with the leader (see the module docstring)."""

    type_name = "follow"
    inputs = {"nav": "nav/truth", "leader": "nav/leader"}
    outputs = {"rpm": "rpm/follow", "tau": "tau/follow"}
    from_other_vehicle = frozenset({"leader"})  # following itself, it would chase its own station
    Params = FollowParams

    @classmethod
    def input_ports(cls, entry: dict[str, Any]) -> dict[str, str]:
        ports = dict(cls.inputs)
        leader = cls.entry_param(entry, "leader")
        if isinstance(leader, str) and leader:
            ports["leader"] = f"/{leader}/nav/truth"
        return ports

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        self.offset = np.array(self.settings.offset, dtype=float)
        self._leader: NavState | None = None

    def velocity_reference(self, nav: Any) -> np.ndarray:
        if self._leader is None or not self.settings.feedforward:
            return np.zeros(4)
        return velocity_in_heading_frame(self._leader, nav.yaw)

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        leader = inputs.get("leader")
        if isinstance(leader, NavState):
            self._leader = leader
            self.position = station_behind(leader, self.offset)
            self.heading = leader.yaw
        return super().step(t, inputs)
