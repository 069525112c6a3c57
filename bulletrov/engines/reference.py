"""Reference engine: the thesis' ROS model in NumPy (body-frame eq. 4.3, quaternion attitude).

Method 1 of the thesis (eq. 4.10): explicit Euler on the body velocity, then the pose with the new
velocity (``nu_{k+1} = nu_k + dt nu_dot_k``, ``eta_{k+1} = eta_k + dt J_q(eta_k) nu_{k+1}``), the
quaternion renormalised each step. ``integrator: rk4`` uses the classic Runge-Kutta scheme instead,
with the thruster wrench held over the step. No collisions.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from bulletrov._jit import kernel
from bulletrov.actuators.thrust_forces import thruster_step
from bulletrov.actuators.base import Actuator
from bulletrov.engines.base import Engine
from bulletrov.frames import quat_kinematics, quat_normalize, quat_to_rotation
from bulletrov.state import finite_difference_acceleration, velocity_ned
from bulletrov.hydro import HydroParams, body_acceleration, current_body, pack_hydro, unpack_hydro
from bulletrov.smallmat import matvec
from bulletrov.vehicle import VehicleModel

EULER = 0
RK4 = 1


@kernel
def state_derivative(p: HydroParams, x: np.ndarray, tau: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
    """d/dt of the NED/FRD 13-state: [R(q) v, T_q(q) omega, nu_dot]."""
    q = x[3:7].copy()
    r = quat_to_rotation(q)
    nu = x[7:13].copy()
    nu_r = nu - current_body(r, current_ned)
    dx = np.empty(13)
    dx[0:3] = matvec(r, nu[:3].copy())
    dx[3:7] = quat_kinematics(q, nu[3:])
    dx[7:13] = body_acceleration(p, r, nu, nu_r, tau, x[2])
    return dx


@kernel
def reference_step(p: HydroParams, x: np.ndarray, tau: np.ndarray, current_ned: np.ndarray, dt: float,
                   method: int) -> np.ndarray:
    """One step of the reference model (EULER: thesis Method 1; RK4: classic Runge-Kutta)."""
    if method == EULER:
        q = x[3:7].copy()
        r = quat_to_rotation(q)
        nu = x[7:13].copy()
        nu_r = nu - current_body(r, current_ned)
        nu_new = nu + dt * body_acceleration(p, r, nu, nu_r, tau, x[2])
        out = np.empty(13)
        out[0:3] = x[0:3] + dt * matvec(r, nu_new[:3].copy())
        out[3:7] = quat_normalize(q + dt * quat_kinematics(q, nu_new[3:]))
        out[7:13] = nu_new
        return out
    k1 = state_derivative(p, x, tau, current_ned)
    k2 = state_derivative(p, x + 0.5 * dt * k1, tau, current_ned)
    k3 = state_derivative(p, x + 0.5 * dt * k2, tau, current_ned)
    k4 = state_derivative(p, x + dt * k3, tau, current_ned)
    out = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    out[3:7] = quat_normalize(out[3:7])
    return out


@kernel
def _reference_kernel(hbuf: np.ndarray, tbuf: np.ndarray, x: np.ndarray, rpm: np.ndarray, wrench: np.ndarray,
                      current_ned: np.ndarray, rho: float, dt: float, method: int, advance: bool,
                      previous: np.ndarray, motor: np.ndarray, lag: np.ndarray, out_x: np.ndarray,
                      out_rpm: np.ndarray, out_thrust: np.ndarray, out_tau: np.ndarray, out_accel: np.ndarray) -> None:
    """Sample (thrusters at state x) into the ``out_*`` views (:class:`bulletrov.sample.SampleViews`);
    if ``advance``, integrate x in place by one step."""
    out_x[:] = x
    # the sample's command slots get the applied command (shaft RPM, or the saturated normalised command)
    tau = thruster_step(tbuf, lag, motor, rpm, x, current_ned, rho, advance, out_rpm, out_thrust) + wrench
    out_tau[:] = tau
    finite_difference_acceleration(x, previous, dt, advance, out_accel)
    if advance:
        x[:] = reference_step(unpack_hydro(hbuf), x, tau, current_ned, dt, method)


@kernel
def _reference_advance(hbuf: np.ndarray, tbuf: np.ndarray, x: np.ndarray, rpm: np.ndarray, wrench: np.ndarray,
                       current_ned: np.ndarray, rho: float, dt: float, method: int, previous: np.ndarray,
                       motor: np.ndarray, lag: np.ndarray, out: np.ndarray, out_x: np.ndarray, out_rpm: np.ndarray,
                       out_thrust: np.ndarray, out_tau: np.ndarray, out_accel: np.ndarray, n: int,
                       rows: np.ndarray) -> None:
    """``n`` steps of :func:`_reference_kernel` in compiled code; ``rows[i]`` gets the sample of step i
    (``out`` is the sample buffer the ``out_*`` views belong to)."""
    for i in range(n):
        _reference_kernel(hbuf, tbuf, x, rpm, wrench, current_ned, rho, dt, method, True, previous, motor, lag,
                          out_x, out_rpm, out_thrust, out_tau, out_accel)
        rows[i, :] = out


class ReferenceEngine(Engine):
    """Pure NumPy/numba integrator of the full Fossen model."""

    name = "reference"

    def __init__(self, model: VehicleModel, current_ned: np.ndarray, dt: float, integrator: str = "euler",
                 actuators: Sequence[Actuator] = (), **_: object) -> None:
        super().__init__(model, current_ned, dt, actuators)
        self._hbuf = pack_hydro(model.hydro)
        self._tbuf = self.thrusters.params
        self._rho = model.water_density
        self._method = RK4 if integrator == "rk4" else EULER
        self._x = np.zeros(13)
        self._x[3] = 1.0

    def reset(self, x_ned: np.ndarray) -> None:
        self.motor[:] = 0.0
        self._x = np.array(x_ned, dtype=float)
        self._x[3:7] = quat_normalize(self._x[3:7])
        self.previous_velocity[:] = velocity_ned(self._x)

    def state_ned(self) -> np.ndarray:
        return self._x.copy()

    def _sample(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        _reference_kernel(self._hbuf, self._tbuf, self._x, rpm, wrench_body, self.current_ned, self._rho,
                          self.dt, self._method, False, self.previous_velocity, self.motor, self.motor_lag,
                          *self.views)
        return self.out

    def _step(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        _reference_kernel(self._hbuf, self._tbuf, self._x, rpm, wrench_body, self.current_ned, self._rho,
                          self.dt, self._method, True, self.previous_velocity, self.motor, self.motor_lag,
                          *self.views)
        return self.out

    def _advance(self, rpm: np.ndarray, wrench_body: np.ndarray, n: int, rows: np.ndarray) -> None:
        _reference_advance(self._hbuf, self._tbuf, self._x, rpm, wrench_body, self.current_ned, self._rho,
                           self.dt, self._method, self.previous_velocity, self.motor, self.motor_lag, self.out,
                           *self.views, n, rows)
