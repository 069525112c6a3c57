"""Extended Kalman filter for position, heading and velocities from the navigation sensors.

State x = [north, east, down, yaw, u, v, w, r]: kinematics p_dot = R_z(yaw) [u, v, w] and
yaw_dot = r, velocities as random walks (process noise). Roll and pitch, which an ROV keeps near zero
by its metacentric stability, pass through from the latest attitude measurement. Each sensor topic
(``sensors/NAME``) updates the parts it measures: pose (position, yaw), velocity (u, v, w, r),
dvl (u, v, w), depth (down), heading (yaw), usbl (position), imu (r).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bulletrov.control.module import Module, ModuleContext, NavState
from bulletrov.control.params import EkfParams
from bulletrov.frames import wrap_angle

# measurement models: sensor type -> (state indices, output field, field components, default std)
MODELS: dict[str, list[tuple[list[int], str, list[int], list[float]]]] = {
    "pose": [([0, 1, 2], "position", [0, 1, 2], [0.1, 0.1, 0.1]), ([3], "euler", [2], [0.01])],
    "velocity": [([4, 5, 6], "linear", [0, 1, 2], [0.02, 0.02, 0.02]), ([7], "angular", [2], [0.005])],
    "dvl": [([4, 5, 6], "velocity", [0, 1, 2], [0.01, 0.01, 0.01])],
    "depth": [([2], "depth", [0], [0.02])],
    "heading": [([3], "attitude", [2], [0.01])],
    "usbl": [([0, 1, 2], "position", [0, 1, 2], [0.5, 0.5, 0.5])],
    "imu": [([7], "angular_rate", [2], [0.002])],
}


class Ekf(Module):
    """Publishes ``nav/estimate`` (a :class:`NavState`) from the sensor topics listed in ``sensors``."""

    type_name = "ekf"
    stage = 20
    inputs: dict[str, str] = {}
    outputs = {"estimate": "nav/estimate"}
    Params = EkfParams

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        ini = context.start
        self.x = np.array([*ini.p_ned, ini.yaw, *ini.nu[0:3], ini.nu[5]], dtype=float)
        self.P = np.diag([1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.1, 0.05]) ** 2
        q = self.settings.process_noise
        self.q_vel = q.velocity  # m/s^2 / sqrt(Hz): random-walk acceleration
        self.q_rate = q.yaw_rate
        self.std = self.settings.measurement_std
        self.sensor_types: dict[str, str] = dict(context.extras.get("sensor_types", {}))
        self.roll_pitch = ini.euler[0:2].copy()
        self._t: float | None = None
        self._used: dict[str, float] = {}
        # one input port per sensor topic
        self.ports = {f"sensor_{i}": topic for i, topic in enumerate(self.settings.sensors)}

    def predict(self, dt: float) -> None:
        if dt <= 0.0:
            return
        yaw = self.x[3]
        c, s = math.cos(yaw), math.sin(yaw)
        u, v, w = self.x[4:7]
        self.x[0] += dt * (c * u - s * v)
        self.x[1] += dt * (s * u + c * v)
        self.x[2] += dt * w
        self.x[3] = wrap_angle(self.x[3] + dt * self.x[7])
        f = np.eye(8)
        f[0, 3] = dt * (-s * u - c * v)
        f[1, 3] = dt * (c * u - s * v)
        f[0, 4], f[0, 5] = dt * c, -dt * s
        f[1, 4], f[1, 5] = dt * s, dt * c
        f[2, 6] = dt
        f[3, 7] = dt
        qd = np.zeros(8)
        qd[4:7] = self.q_vel**2 * dt
        qd[7] = self.q_rate**2 * dt
        self.P = f @ self.P @ f.T + np.diag(qd)

    def update(self, kind: str, values: dict[str, np.ndarray]) -> None:
        for idx, field, comps, std in MODELS.get(kind, []):
            if field not in values:
                continue
            z = np.asarray(values[field], dtype=float).ravel()[comps]
            if not np.all(np.isfinite(z)):
                continue
            sd = np.asarray(self.std.get(kind, {}).get(field, std), dtype=float) * np.ones(len(idx))
            h = np.zeros((len(idx), 8))
            h[np.arange(len(idx)), idx] = 1.0
            y = z - self.x[idx]
            if 3 in idx:
                y[idx.index(3)] = wrap_angle(float(y[idx.index(3)]))
            s_mat = h @ self.P @ h.T + np.diag(sd**2)
            k = self.P @ h.T @ np.linalg.inv(s_mat)
            self.x = self.x + k @ y
            self.x[3] = wrap_angle(self.x[3])
            self.P = (np.eye(8) - k @ h) @ self.P
        if kind == "heading" and "attitude" in values:
            self.roll_pitch = np.asarray(values["attitude"], dtype=float)[0:2].copy()
        elif kind == "pose" and "euler" in values:
            self.roll_pitch = np.asarray(values["euler"], dtype=float)[0:2].copy()

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        self.predict(0.0 if self._t is None else t - self._t)
        self._t = t
        for port, topic in self.ports.items():
            msg = inputs.get(port)
            if msg is None:
                continue
            ts, values, valid = msg
            if self._used.get(port) == ts or not valid:
                continue
            self._used[port] = ts
            self.update(self.sensor_types.get(topic, ""), values)
        nu = np.array([self.x[4], self.x[5], self.x[6], 0.0, 0.0, self.x[7]])
        return {"estimate": NavState(self.x[0:3].copy(), np.array([*self.roll_pitch, self.x[3]]), nu, t)}
