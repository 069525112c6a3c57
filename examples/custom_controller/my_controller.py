"""A user controller: hold a heading and a depth while cruising ahead at constant surge force."""

import math

import numpy as np

from bulletrov.control import Module
from bulletrov.control.allocation import ThrustAllocator


class HeadingDepthHold(Module):
    inputs = {"nav": "nav/truth"}  # port -> default topic (the scenario may rename it)
    outputs = {"rpm": "rpm/custom"}

    def __init__(self, name, params, context):
        super().__init__(name, params, context)
        self.heading = math.radians(params.get("heading_deg", 0.0))
        self.depth = params.get("depth", 5.0)
        self.surge = params.get("surge_force", 60.0)  # N
        self.allocator = ThrustAllocator(context.vehicle.thrusters, context.vehicle.water_density)

    def step(self, t, inputs):
        nav = inputs["nav"]  # a bulletrov.control.NavState: p_ned, euler, nu (NED / FRD, SI)
        if nav is None:
            return {}
        e_psi = math.atan2(math.sin(nav.yaw - self.heading), math.cos(nav.yaw - self.heading))
        yaw_moment = -40.0 * e_psi - 80.0 * nav.nu[5]  # PD on heading [N m]
        heave = -250.0 * (nav.p_ned[2] - self.depth) - 300.0 * nav.nu[2]  # PD on depth [N]
        tau = np.array([self.surge, 0.0, heave, 0.0, 0.0, yaw_moment])  # body forces, FRD at the CO
        return {"rpm": self.allocator.rpm(tau, nav.nu)}  # thrust per thruster -> RPM via K_T(J)
