"""Extended Kalman filter for position, attitude and velocities from the navigation sensors.

State x = [north, east, down, roll, pitch, yaw, u, v, w, p, q, r, c_north, c_east]: the CO in NED, zyx
Euler angles, body FRD velocities and the horizontal current. Process model: p_dot = R(Theta) v,
Theta_dot = T(Theta) omega (Fossen 2011, eq. 2.18 and 2.29), the linear and angular velocities random
walks driven by white acceleration, the current a slow random walk (``process_noise``). The current is
seen only through a DVL's water track (velocity through the water = over ground - current); the
estimate carries it (``NavState.current_ned``) once a water-track sample has been used. Each sensor topic updates what its sensor measures, at the sensor's mount point r
and axes R_bs from the vehicle file, so that a depth cell below the CO or a USBL transponder behind
it does not bias the estimate:

==========  ==========================================================
pose        position = p + R r; euler = Theta
velocity    linear = v + omega x r; angular = omega (body axes)
dvl         velocity = R_bs^T (v + omega x r); water_velocity = R_bs^T (v + omega x r - R^T c)
depth       depth = (p + R r)_down
heading     attitude = Euler angles of R R_bs
usbl        position = p + R r
imu         angular_rate = R_bs^T omega
==========  ==========================================================

The models and the predict/update steps are compiled kernels (:mod:`bulletrov.control.ekf_math`);
angle innovations are wrapped. A measurement that arrives late (a sensor latency; samples carry the time
they were taken) is compared with the state carried back to that time by the process model.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bulletrov._jit import ahead
from bulletrov.control import ekf_math as em
from bulletrov.control.module import Module, ModuleContext, NavState
from bulletrov.control.params import EkfParams


class Ekf(Module):
    """Publishes ``nav/estimate`` (a :class:`NavState`) from the sensor topics listed in ``sensors``.

    Every sensor port is queued: each tick the filter uses every sample delivered since the previous
    one (an IMU at 100 Hz into the filter at 10 Hz: all ten), in the order they were taken. Fed
    directly (without the simulation), a port may also take one ``(stamp, values, valid)`` sample.
    """

    type_name = "ekf"
    stage = 20
    inputs: dict[str, str] = {}
    outputs = {"estimate": "nav/estimate"}
    Params = EkfParams

    @classmethod
    def input_ports(cls, entry: dict[str, Any]) -> dict[str, str]:
        return {f"sensor_{i}": t for i, t in enumerate(entry.get("sensors", []))}

    @classmethod
    def queued_ports(cls, entry: dict[str, Any]) -> set[str]:
        return set(cls.input_ports(entry))

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        ini = context.start
        self.x = np.array([*ini.p_ned, *ini.euler, *ini.nu, 0.0, 0.0], dtype=float)
        self.P = np.diag([1.0] * 3 + [0.1] * 3 + [0.1] * 3 + [0.05] * 3 + [0.2] * 2) ** 2
        q = self.settings.process_noise
        self.q_diag = np.array([0.0] * 6 + [q.linear**2] * 3 + [q.angular**2] * 3 + [q.current**2] * 2)
        self.current_seen = False  #: a water-track sample was used: the current is observed
        self.sensor_types: dict[str, str] = {s.topic: s.type for s in context.sensors}
        self.mounts = {s.topic: (np.asarray(s.position, dtype=float), np.ascontiguousarray(s.rotation, dtype=float))
                       for s in context.sensors}
        self._std = {(kind, field): np.asarray(self.settings.measurement_std.get(kind, {}).get(field, model[2]),
                                               dtype=float)
                     for kind, fields in em.MODELS.items() for field, model in fields.items()}
        self._t: float | None = None
        # one input port per sensor topic
        self.ports = {f"sensor_{i}": topic for i, topic in enumerate(self.settings.sensors)}
        #: samples used per sensor port (each is used once)
        self.samples_used: dict[str, int] = {port: 0 for port in self.ports}
        self._last_stamp: dict[str, float] = {}
        ahead(em.predict, self.x, self.P, 0.0, self.q_diag)  # compiled before the loop
        ahead(em.update, self.x, self.P, np.zeros(1), np.zeros(1), 0, False, np.zeros(3), np.eye(3), 0.0)

    def predict(self, dt: float) -> None:
        """Propagate x and P over dt."""
        if dt > 0.0:
            self.x, self.P = em.predict(self.x, self.P, dt, self.q_diag)

    def update(self, kind: str, values: dict[str, np.ndarray], topic: str = "", valid: bool = True,
               age: float = 0.0) -> None:
        """Correct with the fields of one sensor sample (``kind`` is the sensor type) taken ``age`` [s] ago."""
        r, r_bs = self.mounts.get(topic, (np.zeros(3), np.eye(3)))
        for field, (model, is_angle, _) in em.MODELS.get(kind, {}).items():
            if field not in values or not (valid or (kind, field) in em.WITHOUT_LOCK):
                continue
            z = np.asarray(values[field], dtype=float).ravel()
            if not np.all(np.isfinite(z)):
                continue
            std = self._std[(kind, field)] * np.ones(len(z))
            self.x, self.P = em.update(self.x, self.P, z, std, model, is_angle, r, r_bs, age)
            if model == em.MOUNT_WATER_VELOCITY_SENSOR:
                self.current_seen = True

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        samples = []  # (time taken, port order, port, sample) of every sample since the last tick
        for i, port in enumerate(self.ports):
            got = inputs.get(port)
            if isinstance(got, tuple):  # one sample (the block fed directly): used once per stamp
                if self._last_stamp.get(port) != got[0]:
                    self._last_stamp[port] = got[0]
                    samples.append((got[0], i, port, got))
                continue
            for msg in got or ():  # the queued port: every sample since the previous tick
                samples.append((msg.value[0], i, port, msg.value))
        samples.sort(key=lambda s: (s[0], s[1]))
        if self._t is None:
            self._t = min([t] + [s[0] for s in samples])
        # in the order they were taken: predict to each sample's time and update there; a sample older
        # than the filter's time (a latency longer than a tick) is compared with the state carried back
        for ts, _, port, (_, values, valid) in samples:
            if ts > self._t:
                self.predict(ts - self._t)
                self._t = ts
            topic = self.ports[port]
            self.samples_used[port] += 1
            self.update(self.sensor_types.get(topic, ""), values, topic, valid, max(0.0, self._t - ts))
        if t > self._t:
            self.predict(t - self._t)
            self._t = t
        current = np.array([self.x[12], self.x[13], 0.0]) if self.current_seen else None
        return {"estimate": NavState(self.x[0:3].copy(), self.x[3:6].copy(), self.x[6:12].copy(), t, current)}
