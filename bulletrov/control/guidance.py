"""Line-of-sight guidance (thesis section 4.4; Fossen 2011 ch. 10): LOS A and LOS B modules."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from bulletrov.control.messages import Guidance
from bulletrov.control.module import Module, ModuleContext
from bulletrov.control.params import LosAParams, LosBParams
from bulletrov.control.paths import along_cross_track
from bulletrov.frames import wrap_angle
from bulletrov.hydro import sway_skid_rate

SKID_STEP = 0.05  #: [s] integration step of the skid prediction


class LosLaw:
    """Lookahead-based steering, eq. 4.16-4.18: chi_d = alpha_k + atan(-Kp e - Ki int e - Kd e_dot),
    Kp = 1/lookahead.

    The integral is clamped (anti-windup) so that Ki |int e| <= ``integral_limit``. ``kd`` [s/m] (0 in
    the thesis) damps the cross-track loop: an ROV's course follows its heading only through the slow
    sway dynamics (about 10 s for Minerva), which leaves the plain law underdamped; e_dot is the change
    of e between steps on the same segment.
    """

    def __init__(self, lookahead: float, ki: float = 0.0, integral_limit: float = 1.0, kd: float = 0.0) -> None:
        self.kp = 1.0 / float(lookahead)
        self.ki = float(ki)
        self.kd = float(kd)
        self.limit = float(integral_limit)
        self.integral = 0.0
        self._e_prev: float | None = None
        self.e_rate = 0.0

    def reset(self) -> None:
        """A new segment: e is measured from another line."""
        self.integral = 0.0
        self._e_prev = None

    def course(self, alpha: float, e: float, dt: float) -> float:
        if self.ki > 0.0:
            self.integral = float(np.clip(self.integral + e * dt, -self.limit / self.ki, self.limit / self.ki))
        if self._e_prev is not None and dt > 0.0:
            self.e_rate = (e - self._e_prev) / dt
        else:
            self.e_rate = 0.0
        self._e_prev = e
        return wrap_angle(alpha + math.atan(-self.kp * e - self.ki * self.integral - self.kd * self.e_rate))


def sideslip(u: float, v: float, min_speed: float = 0.15, limit: float = math.radians(30.0)) -> float:
    """beta = asin(v / U), eq. 4.21, while moving ahead: 0 below ``min_speed`` forward, and within
    +-``limit`` (at low speed the sway from a current would otherwise ask for a sideways heading)."""
    if u < min_speed:
        return 0.0
    return max(-limit, min(limit, math.asin(max(-1.0, min(1.0, v / math.hypot(u, v))))))


class _Los(Module):
    stage = 30

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        p = self.settings
        self.law = LosLaw(p.lookahead, p.ki, p.integral_limit, p.kd)
        self.speed = p.speed
        self.radius = p.acceptance_radius
        self._last_t: float | None = None
        self._arrival: Guidance | None = None

    def _publish(self, g: Guidance) -> dict[str, Any]:
        """The guidance, latched at the last waypoint: from the first arrival on, speed 0 and the heading
        and depth of that moment (the vehicle stops and holds heading; switch to DP to hold position)."""
        if self._arrival is None and g.done:
            self._arrival = g
        if self._arrival is not None:
            g = replace(g, heading=self._arrival.heading, depth=self._arrival.depth, speed=0.0, done=True)
        return {"guidance": g}

    def _dt(self, t: float) -> float:
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        return dt


class LosA(_Los):
    """LOS A: steers along the waypoint pair published by a waypoint publisher; no sideslip
    compensation (it reads no velocity), so psi_d = chi_d."""

    type_name = "los_a"
    inputs = {"waypoints": "waypoints", "nav": "nav/truth"}
    outputs = {"guidance": "guidance/los_a"}
    Params = LosAParams

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        pair, nav = inputs.get("waypoints"), inputs.get("nav")
        if pair is None or nav is None:
            return {}
        alpha, s, e, length = along_cross_track(pair.previous, pair.next, nav.p_ned[:2])
        if pair.index != getattr(self, "_index", pair.index):
            self.law.reset()  # e is measured from the new segment
        self._index = pair.index
        chi = self.law.course(alpha, e, self._dt(t))
        done = pair.last and math.hypot(*(pair.next[:2] - nav.p_ned[:2])) <= self.radius
        return self._publish(Guidance(chi, float(pair.next[2]), self.speed, pair.index, e, s, done))


class LosB(_Los):
    """LOS B: holds the whole path, switches waypoints on along-track distance (eq. 4.23) and
    compensates the sideslip (eq. 4.20-4.21): beta = asin(v_beta / U) with v_beta the drift, the body
    sway not explained by turning low-pass filtered as a north-east vector (``sideslip_filter`` [s], 20 s;
    0 takes the instantaneous sway), plus a fraction of the turning skid predicted by the vehicle's
    sway model (:func:`bulletrov.hydro.sway_skid_rate`). When the navigation input knows the current
    (an EKF with a DVL water track), its part across the body is the drift instead
    (``sideslip_source: auto``; ``sway`` always filters the sway)."""

    type_name = "los_b"
    inputs = {"path": "path", "nav": "nav/truth"}
    outputs = {"guidance": "guidance/los_b"}
    Params = LosBParams

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        self.k = 1
        self.compensate = self.settings.sideslip
        # The body sway v also moves with the vehicle's own yaw: a heading change turns the ground
        # velocity in the body frame at once, and beta = asin(v/U) then makes the heading command chase
        # the heading (a course loop through the slow sway dynamics, which oscillates). The sway is
        # therefore low-pass filtered as a world-frame (NED) vector, which stays put when the vehicle
        # turns (a current has one direction on every leg), and projected on the body each step.
        self.beta_tau = self.settings.sideslip_filter
        self.drift_ne = np.zeros(2)
        # A turning vehicle skids outwards through the water (its own sway, not the current's): with the
        # vehicle's sway model the skid is predicted and taken out before the drift is filtered, and a
        # fraction of it (``skid_feedforward``) enters beta at once. All of it closes a loop through the
        # yaw rate (heading command -> r -> skid -> heading command) that oscillates; 0.25-0.4 did best
        # over lawn mower, straight, sine and spiral paths with and without current.
        vehicle = context.vehicle
        self.hydro = vehicle.hydro if (vehicle is not None and self.settings.skid_model) else None
        self.skid = 0.0  #: predicted water-relative sway from turning [m/s]
        self.beta = 0.0

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        path, nav = inputs.get("path"), inputs.get("nav")
        if path is None or nav is None:
            return {}
        wp = path.waypoints
        while True:
            alpha, s, e, length = along_cross_track(wp[self.k - 1], wp[self.k], nav.p_ned[:2])
            if self.k < len(wp) - 1 and length - s <= self.radius:
                self.k += 1
                self.law.reset()  # e is measured from the new segment
                continue
            break
        dt = self._dt(t)
        chi = self.law.course(alpha, e, dt)
        if self.compensate:
            c, sn = math.cos(nav.yaw), math.sin(nav.yaw)
            current = nav.current_ned if self.settings.sideslip_source == "auto" else None
            u_r = float(nav.nu[0]) - (0.0 if current is None else c * current[0] + sn * current[1])
            if self.hydro is not None and dt > 0.0:
                n_sub = max(1, int(math.ceil(dt / SKID_STEP)))
                for _ in range(n_sub):
                    self.skid += dt / n_sub * sway_skid_rate(self.hydro, u_r, self.skid, float(nav.nu[5]))
            if current is not None:  # the navigation knows the current: its part across the body
                v_drift = -sn * float(current[0]) + c * float(current[1])
            else:
                v = float(nav.nu[1]) - self.skid
                sway_ne = np.array([-sn * v, c * v])  # the body sway not explained by turning, in north-east
                a = dt / (self.beta_tau + dt) if self.beta_tau > 0 else 1.0
                self.drift_ne += a * (sway_ne - self.drift_ne)
                v_drift = -sn * self.drift_ne[0] + c * self.drift_ne[1]  # back onto today's body y axis
            self.beta = sideslip(float(nav.nu[0]), v_drift + self.settings.skid_feedforward * self.skid)
        done = self.k == len(wp) - 1 and length - s <= self.radius
        return self._publish(Guidance(wrap_angle(chi - self.beta), float(wp[self.k, 2]), self.speed, self.k, e, s, done))
