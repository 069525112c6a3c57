"""Controllers: DP PID (eq. 4.24) and the path controller (eq. 4.26-4.30), both turning desired
body forces into RPM through the thruster model (:class:`~bulletrov.control.allocation.ThrustAllocator`).

Gains a scenario leaves out are derived from the vehicle model by pole placement
(:mod:`bulletrov.control.tuning`); :attr:`Module.settings` then holds the gains actually used.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bulletrov.control import tuning
from bulletrov.control.allocation import ThrustAllocator
from bulletrov.control.module import Module, ModuleContext
from bulletrov.control.params import DpParams, PathControllerParams
from bulletrov.frames import wrap_angle


#: significant digits of derived gains (so that the resolved scenario shows the values used, readably)
GAIN_DIGITS = 4


def _rounded(x: float) -> float:
    return float(f"{float(x):.{GAIN_DIGITS}g}")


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
        min_thrust = self.settings.min_thrust
        if min_thrust is None:
            min_thrust = tuning.allocator_threshold(vehicle) if vehicle is not None else 0.0
            self.settings = self.settings.model_copy(update={"min_thrust": min_thrust})
        self.allocator = ThrustAllocator(vehicle.thrusters, vehicle.water_density, min_thrust) \
            if vehicle is not None else None
        self._last_t: float | None = None

    def _attitude(self) -> None:
        """Roll and pitch hold (:attr:`roll`, :attr:`pitch`): given gains win, the rest derived."""
        a = self.settings.attitude
        keys = ("kp", "kd", "ki", "limit")
        if any(getattr(a, k) is None for k in keys):
            d = self.settings.design
            design = tuning.Design(float(d.damping_ratio), float(d.integral_ratio), float(d.thrust_share),
                                   math.radians(d.attitude_step_deg))
            roll, pitch = tuning.attitude_gains(self._need_vehicle(), design, float(d.integral_share),
                                                float(d.speed), self.context.rate)
            pick = {"kp": "kp", "kd": "kd", "ki": "ki", "limit": "integral_limit"}
            a = a.model_copy(update={k: [_rounded(getattr(roll, pick[k])), _rounded(getattr(pitch, pick[k]))]
                                     for k in keys if getattr(a, k) is None})
            self.settings = self.settings.model_copy(update={"attitude": a})
        self.roll = Pid(a.kp[0], a.ki[0], a.kd[0], a.limit[0])
        self.pitch = Pid(a.kp[1], a.ki[1], a.kd[1], a.limit[1])

    def level(self, nav: Any, dt: float) -> tuple[float, float]:
        """Roll and pitch moments [N m] holding the vehicle level."""
        return (self.roll(float(nav.euler[0]), float(nav.nu[3]), dt),
                self.pitch(float(nav.euler[1]), float(nav.nu[4]), dt))

    def _design(self) -> tuple[tuning.Design, float]:
        """The ``design`` section as the tuning's position design and the heading step [rad]."""
        d = self.settings.design
        return (tuning.Design(float(d.damping_ratio), float(d.integral_ratio), float(d.thrust_share),
                              float(d.position_step)), math.radians(d.heading_step_deg))

    def _need_vehicle(self) -> Any:
        vehicle = self.context.vehicle
        if vehicle is None:
            raise ValueError("gains left out are derived from the vehicle model, and there is none: give every gain")
        return vehicle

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
        keys = ("kp", "kd", "ki", "integral_limit")
        if any(getattr(g, k) is None for k in keys):  # derived from the vehicle; given keys win
            pos, heading_step = self._design()
            d = self.settings.design
            derived = tuning.dp_gains(self._need_vehicle(), pos, heading_step, float(d.integral_share),
                                      float(d.speed), context.rate)
            g = g.model_copy(update={k: [_rounded(x) for x in getattr(derived, k)] for k in keys
                                     if getattr(g, k) is None})
            self.settings = self.settings.model_copy(update={"gains": g})
        self.kp, self.kd, self.ki = (np.array(v, dtype=float) for v in (g.kp, g.kd, g.ki))
        self.limit = np.array(g.integral_limit, dtype=float)
        self._attitude()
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
        k, m = self.level(nav, dt)
        tau = np.array([pc[0], pc[1], pc[2], k, m, pc[3]])
        return {"rpm": self.to_rpm(tau, nav), "tau": tau}


#: [m/s] the speed the path controller's speed loop is designed at when neither ``design.cruise_speed``
#: nor ``speed`` is given: the LOS guidance's default speed
DEFAULT_CRUISE_SPEED = 0.5


class PathController(_RpmController):
    """Heading PID (eq. 4.26), depth PI (4.27) with a derivative on the depth rate (``kd``; 0 gives the
    thesis' PI), speed PI (4.28) with the speed reduced linearly to 0 at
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
        gains = self.settings.gains
        groups = {"heading": ("kp", "ki", "kd", "limit"), "depth": ("kp", "ki", "kd", "limit"),
                  "speed": ("kp", "ki", "limit")}
        if any(getattr(getattr(gains, grp), k) is None for grp, keys in groups.items() for k in keys):
            pos, heading_step = self._design()
            d = self.settings.design
            cruise = d.cruise_speed if d.cruise_speed is not None else (
                self.settings.speed if self.settings.speed else DEFAULT_CRUISE_SPEED)
            derived = tuning.path_gains(self._need_vehicle(), pos, heading_step, float(d.integral_share),
                                        float(cruise), float(d.speed), context.rate)
            update = {}
            for grp, keys in groups.items():
                have, got = getattr(gains, grp), getattr(derived, grp)
                fill = {k: _rounded(got.integral_limit if k == "limit" else getattr(got, k))
                        for k in keys if getattr(have, k) is None}
                update[grp] = have.model_copy(update=fill)
            gains = gains.model_copy(update=update)
            self.settings = self.settings.model_copy(update={"gains": gains})
        h, d_, sp = gains.heading, gains.depth, gains.speed
        self.heading = Pid(h.kp, h.ki, h.kd, h.limit, math.radians(h.band_deg))
        self.depth = Pid(d_.kp, d_.ki, d_.kd, d_.limit)
        self.speed = Pid(sp.kp, sp.ki, 0.0, sp.limit)
        self._attitude()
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
        roll, pitch = float(nav.euler[0]), float(nav.euler[1])
        z_rate = (-math.sin(pitch) * nav.nu[0] + math.cos(pitch) * math.sin(roll) * nav.nu[1]
                  + math.cos(pitch) * math.cos(roll) * nav.nu[2])  # d(depth)/dt
        z = self.depth(float(nav.p_ned[2]) - g.depth, float(z_rate), dt)
        x = self.speed(float(nav.nu[0]) - u_d, 0.0, dt) + self._d_lin * u_d + self._d_quad * u_d * abs(u_d)
        k, m = self.level(nav, dt)
        tau = np.array([x, 0.0, z, k, m, n])
        return {"rpm": self.to_rpm(tau, nav), "tau": tau}
