"""The engine interface: a fixed-step integrator of one vehicle driven by thruster RPM and a wrench."""

from __future__ import annotations

import numpy as np

from bulletrov.actuators.thrust_forces import ThrustForces
from bulletrov.thrusters import motor_params
from bulletrov.vehicle import VehicleModel


class Engine:
    """One vehicle in one world, stepped at a fixed ``dt``.

    ``step(rpm, wrench_body)`` samples the current state and advances one step: ThrustForces turns the
    RPM command into a body wrench, ``wrench_body`` (FRD at the CO) is added, the engine adds the water's
    forces itself. After a call, :attr:`out` holds the sample at the *start* of that step:

    ``[x_ned (13: p, q wxyz, nu), rpm applied (N), thrust (N) [N], tau_ext (6) [N, N m],
    accel_ned (3) [m/s^2], alpha_frd (3) [rad/s^2]]`` -- the last two over the step that led here.

    ``sample(...)`` fills :attr:`out` without advancing; ``state_ned()`` is the current 13-state.
    """

    name = "engine"

    def __init__(self, model: VehicleModel, current_ned: np.ndarray, dt: float) -> None:
        self.model = model
        self.dt = float(dt)
        self.current_ned = np.asarray(current_ned, dtype=float)
        self.thrusters = ThrustForces(model, self.current_ned)
        n = model.n_thrusters
        self.n_thrusters = n
        self.out = np.zeros(13 + 2 * n + 12)
        tc = model.thruster_time_constant if len(model.thruster_time_constant) == n else np.zeros(n)
        self.motor = np.zeros(n)  #: shaft speeds [RPM] (the thrusters start at rest)
        self.motor_lag = motor_params(tc, model.thrusters.max_rpm, self.dt)  #: lag factors (1: none), max RPM
        self.previous_velocity = np.zeros(6)  #: velocity_ned() of the previous step (accelerations)

    @property
    def out_columns(self) -> list[str]:
        n = self.n_thrusters
        return (["north", "east", "down", "q_w", "q_x", "q_y", "q_z", "u", "v", "w", "p", "q", "r"]
                + [f"rpm_{i + 1}" for i in range(n)] + [f"thrust_{i + 1}" for i in range(n)]
                + ["tau_x", "tau_y", "tau_z", "tau_k", "tau_m", "tau_n"]
                + ["a_north", "a_east", "a_down", "alpha_p", "alpha_q", "alpha_r"])

    def set_current(self, current_ned: np.ndarray) -> None:
        """The current [m/s NED] from the next step on (written in place: the actuators share the array)."""
        self.current_ned[:] = current_ned

    def reset(self, x_ned: np.ndarray) -> None:
        raise NotImplementedError

    def state_ned(self) -> np.ndarray:
        raise NotImplementedError

    def sample(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def step(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def advance(self, rpm: np.ndarray, wrench_body: np.ndarray, n: int, log: np.ndarray, k0: int,
                stride: int) -> None:
        """``n`` steps with constant inputs from global step ``k0``; sample k goes to ``log[k // stride]``
        when ``k % stride == 0``. Engines override this with a faster loop; the result is the same."""
        for k in range(k0, k0 + n):
            out = self.step(rpm, wrench_body)
            if k % stride == 0:
                log[k // stride] = out

    def close(self) -> None:
        pass
