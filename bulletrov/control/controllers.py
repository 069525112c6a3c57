"""Controllers: DP PID (eq. 4.24) and the path controller (eq. 4.26-4.30), both turning desired
body forces into RPM through the thruster model (:class:`~bulletrov.control.allocation.ThrustAllocator`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bulletrov.control.allocation import ThrustAllocator
from bulletrov.control.module import Module, ModuleContext
from bulletrov.control.params import DpParams, PathControllerParams
from bulletrov.frames import wrap_angle


class Pid:
    """u = -kp e - kd e_dot - ki int e, the integral clamped so that |ki int e| <= limit, and only
    accumulated while |e| <= ``band`` (anti-windup: large transients, such as a turn at a waypoint,
    do not charge the integrator)."""

    def __init__(self, kp: float, ki: float = 0.0, kd: float = 0.0, limit: float = math.inf,
                 band: float = math.inf) -> None:
        self.kp, self.ki, self.kd, self.limit = float(kp), float(ki), float(kd), float(limit)
        self.band = float(band)
        self.integral = 0.0

    def __call__(self, error: float, rate: float, dt: float) -> float:
        if self.ki > 0.0 and abs(error) <= self.band:
            bound = self.limit / self.ki
            self.integral = float(np.clip(self.integral + error * dt, -bound, bound))
        return -self.kp * error - self.kd * rate - self.ki * self.integral


class _RpmController(Module):
    stage = 40

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        vehicle = context.vehicle
        min_thrust = getattr(self.settings, "min_thrust", 1.0)
        self.allocator = ThrustAllocator(vehicle.thrusters, vehicle.water_density, min_thrust) \
            if vehicle is not None else None
        self._last_t: float | None = None

    def _dt(self, t: float) -> float:
        dt = self.context.dt if self._last_t is None else t - self._last_t
        self._last_t = t
        return dt

    def to_rpm(self, tau: np.ndarray, nav: Any) -> np.ndarray:
        """RPM for a desired body wrench at the water-relative velocity: the navigation's velocity with
        its current taken out when it knows one (else over ground, as if the water stood still)."""
        assert self.allocator is not None
        nu = nav.nu
        current = getattr(nav, "current_ned", None)
        if current is not None:
            c, s = math.cos(nav.yaw), math.sin(nav.yaw)
            nu = nu.copy()
            nu[0] -= c * current[0] + s * current[1]
            nu[1] -= -s * current[0] + c * current[1]
        return self.allocator.rpm(tau, nu)


class DpController(_RpmController):
    """Dynamic positioning, eq. 4.24: tau = -R^T(psi) Kp (eta - eta_d) - Kd nu - R^T(psi) Ki int (eta - eta_d)
    in surge, sway, heave and yaw (roll and pitch left to the vehicle's stability)."""

    type_name = "dp"
    inputs = {"nav": "nav/truth"}
    outputs = {"rpm": "rpm/dp", "tau": "tau/dp"}
    Params = DpParams

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        g, sp = self.settings.gains, self.settings.setpoint
        self.kp, self.kd, self.ki = (np.array(v, dtype=float) for v in (g.kp, g.kd, g.ki))
        self.limit = np.array(g.integral_limit, dtype=float)
        ini = context.start
        self.position = np.array(sp.position_ned if sp.position_ned is not None else ini.p_ned, dtype=float)
        self.heading = math.radians(sp.heading_deg) if sp.heading_deg is not None else ini.yaw
        self.integral = np.zeros(4)

    def activated(self, t: float, nav: Any) -> None:
        """With ``setpoint.hold_at_switch``: hold where the vehicle is now (integrators start empty)."""
        if self.settings.setpoint.hold_at_switch and nav is not None:
            self.position = np.array(nav.p_ned, dtype=float)
            self.heading = nav.yaw
            self.integral = np.zeros(4)

    def velocity_reference(self, nav: Any) -> np.ndarray:
        """The velocity (u, v, w, r) the damping term brings the vehicle to: at rest (a moving setpoint,
        as :class:`~bulletrov.control.formation.FollowController`'s, gives its own)."""
        return np.zeros(4)

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        nav = inputs.get("nav")
        if nav is None:
            return {}
        dt = self._dt(t)
        psi = nav.yaw
        e = np.array([*(nav.p_ned - self.position), wrap_angle(psi - self.heading)])
        bound = np.where(self.ki > 0, self.limit / np.maximum(self.ki, 1e-12), 0.0)
        self.integral = np.clip(self.integral + e * dt, -bound, bound)
        c, s = math.cos(psi), math.sin(psi)
        rt = np.array([[c, s, 0.0, 0.0], [-s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
        nu4 = nav.nu[[0, 1, 2, 5]] - self.velocity_reference(nav)
        pc = -rt @ (self.kp * e) - self.kd * nu4 - rt @ (self.ki * self.integral)
        tau = np.array([pc[0], pc[1], pc[2], 0.0, 0.0, pc[3]])
        return {"rpm": self.to_rpm(tau, nav), "tau": tau}


class PathController(_RpmController):
    """Heading PID (eq. 4.26), depth PI (4.27), speed PI (4.28) with the speed reduced linearly to 0 at
    90 deg heading error (4.29), plus the steady-state surge damping D(u_d) u_d as feed-forward.

    The heading integrator only runs within +-``band_deg`` (10 deg) of the setpoint: a 90 deg turn at a
    waypoint would otherwise charge it, and the charge leaves a heading bias that decays with
    kp/ki = 30 s, far into the next leg (on a lawn mower it even happens to crab into a cross current).
    """

    type_name = "path_controller"
    inputs = {"guidance": "guidance/los_b", "nav": "nav/truth"}
    outputs = {"rpm": "rpm/path", "tau": "tau/path"}
    Params = PathControllerParams

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        h, d, sp = self.settings.gains.heading, self.settings.gains.depth, self.settings.gains.speed
        self.heading = Pid(h.kp, h.ki, h.kd, h.limit, math.radians(h.band_deg))
        self.depth = Pid(d.kp, d.ki, 0.0, d.limit)
        self.speed = Pid(sp.kp, sp.ki, 0.0, sp.limit)
        self.max_speed = self.settings.speed
        v = context.vehicle
        self._d_lin = float(v.hydro.d_lin[0, 0]) if v is not None else 0.0
        self._d_quad = float(v.hydro.d_quad[0, 0]) if v is not None else 0.0
        self.desired_speed = 0.0

    def speed_setpoint(self) -> float | None:
        return self.desired_speed

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        g, nav = inputs.get("guidance"), inputs.get("nav")
        if g is None or nav is None:
            return {}
        dt = self._dt(t)
        e_psi = wrap_angle(nav.yaw - g.heading)
        top = float(self.max_speed) if self.max_speed is not None else g.speed
        top = min(top, g.speed) if g.done else top
        u_d = max(0.0, top * (1.0 - abs(e_psi) / (math.pi / 2)))  # eq. 4.29
        self.desired_speed = u_d
        n = self.heading(e_psi, float(nav.nu[5]), dt)
        z = self.depth(float(nav.p_ned[2]) - g.depth, 0.0, dt)
        x = self.speed(float(nav.nu[0]) - u_d, 0.0, dt) + self._d_lin * u_d + self._d_quad * u_d * abs(u_d)
        tau = np.array([x, 0.0, z, 0.0, 0.0, n])
        return {"rpm": self.to_rpm(tau, nav), "tau": tau}
