"""ThrustForces: command per thruster (RPM or normalised command) -> thrust per thruster -> body wrench
(FRD at the CO)."""

from __future__ import annotations

import numpy as np

from bulletrov._jit import inline_kernel, kernel
from bulletrov.frames import quat_to_rotation
from bulletrov.hydro import current_body
from bulletrov.thrusters import MODEL_KT, PACKED_MODEL, advance_velocities, allocate, command_thrust, motor_rpm, \
    pack_thrusters, saturate_rpm, thrust_from_rps, unpack_command, unpack_thrusters
from bulletrov.vehicle import VehicleModel


@kernel
def thrust_wrench(tbuf: np.ndarray, x_ned: np.ndarray, rpm_command: np.ndarray, current_ned: np.ndarray,
                  water_density: float, out_rpm: np.ndarray, out_thrust: np.ndarray) -> np.ndarray:
    """Body wrench [N, N m] of the thrusters for an RPM command at state ``x_ned``.

    Writes the applied (saturated) RPM and the thrust per thruster [N] into ``out_rpm``/``out_thrust``.
    ``tbuf`` is :func:`bulletrov.thrusters.pack_thrusters` of the vehicle's thrusters.
    """
    tp = unpack_thrusters(tbuf)
    nu_r = x_ned[7:13] - current_body(quat_to_rotation(x_ned[3:7]), current_ned)
    rpm = saturate_rpm(rpm_command, tp.max_rpm)
    thrust = thrust_from_rps(rpm / 60.0, advance_velocities(tp.advance, tp.axis, nu_r), tp, water_density)
    out_rpm[:] = rpm
    out_thrust[:] = thrust
    return allocate(tp.allocation, thrust)


@inline_kernel
def thruster_step(tbuf: np.ndarray, dyn: np.ndarray, state: np.ndarray, command: np.ndarray, x_ned: np.ndarray,
                  current_ned: np.ndarray, water_density: float, update: bool, out_command: np.ndarray,
                  out_thrust: np.ndarray) -> np.ndarray:
    """Body wrench [N, N m] of the thrusters over the coming step, for either thrust model.

    ``kt``: ``dyn`` is :func:`bulletrov.thrusters.motor_params`, ``state`` the shaft speeds [RPM];
    ``out_command`` gets the applied shaft speeds. ``command``: ``dyn`` is
    :func:`bulletrov.thrusters.discrete_dynamics`, ``state`` the transfer-function states (N k);
    ``out_command`` gets the saturated command. With ``update`` the state advances one step.
    """
    if tbuf[PACKED_MODEL] == MODEL_KT:
        return kt_thruster_step(tbuf, dyn, state, command, x_ned, current_ned, water_density, update, out_command,
                                out_thrust)
    return command_wrench(tbuf, dyn, state, command, update, out_command, out_thrust)


@inline_kernel
def kt_thruster_step(tbuf: np.ndarray, lag: np.ndarray, shaft: np.ndarray, rpm: np.ndarray, x_ned: np.ndarray,
                     current_ned: np.ndarray, water_density: float, update: bool, out_rpm: np.ndarray,
                     out_thrust: np.ndarray) -> np.ndarray:
    """:func:`thruster_step` of a K_T thruster set: the shaft-speed lag, then thrust by K_T(J)."""
    applied = motor_rpm(rpm, shaft, lag, update, out_rpm)
    return thrust_wrench(tbuf, x_ned, applied, current_ned, water_density, out_rpm, out_thrust)


@kernel
def command_wrench(tbuf: np.ndarray, dyn: np.ndarray, state: np.ndarray, command: np.ndarray, update: bool,
                   out_command: np.ndarray, out_thrust: np.ndarray) -> np.ndarray:
    """Body wrench [N, N m] of a ``command``-model thruster set (see :func:`thruster_step`)."""
    cv = unpack_command(tbuf)
    command_thrust(command, state, dyn, cv, update, out_command, out_thrust)
    return allocate(cv.allocation, out_thrust)


class ThrustForces:
    """The thrusters of one vehicle: the command saturated, thrust by K_T(J) (RPM) or by the command curve,
    tau = T f."""

    def __init__(self, model: VehicleModel, current_ned: np.ndarray) -> None:
        self.params = pack_thrusters(model.thrusters)
        self.water_density = model.water_density
        self.current_ned = np.asarray(current_ned, dtype=float)
        self.count = model.n_thrusters

    def wrench(self, x_ned: np.ndarray, rpm_command: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(body wrench, applied command, thrust per thruster [N]) at state ``x_ned``; steady thrust (no
        motor lag or thruster dynamics)."""
        rpm = np.zeros(self.count)
        thrust = np.zeros(self.count)
        cmd = np.asarray(rpm_command, dtype=float)
        if self.params[PACKED_MODEL] == MODEL_KT:
            tau = thrust_wrench(self.params, np.asarray(x_ned, dtype=float), cmd, self.current_ned,
                                self.water_density, rpm, thrust)
        else:
            tau = thruster_step(self.params, np.array([0.0, 1.0]), np.zeros(0), cmd, np.asarray(x_ned, dtype=float),
                                self.current_ned, self.water_density, False, rpm, thrust)
        return tau, rpm, thrust
