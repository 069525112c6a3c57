"""ThrustForces: commanded RPM per thruster -> thrust per thruster -> body wrench (FRD at the CO)."""

from __future__ import annotations

import numpy as np

from bulletrov._jit import kernel
from bulletrov.frames import quat_to_rotation
from bulletrov.hydro import current_body
from bulletrov.thrusters import advance_velocities, allocate, pack_thrusters, saturate_rpm, thrust_from_rps, \
    unpack_thrusters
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


class ThrustForces:
    """The thrusters of one vehicle: RPM saturated at max_rpm, thrust by K_T(J) and theta, tau = T f."""

    def __init__(self, model: VehicleModel, current_ned: np.ndarray) -> None:
        self.params = pack_thrusters(model.thrusters)
        self.water_density = model.water_density
        self.current_ned = np.asarray(current_ned, dtype=float)
        self.count = model.n_thrusters

    def wrench(self, x_ned: np.ndarray, rpm_command: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(body wrench, applied RPM, thrust per thruster [N]) at state ``x_ned``."""
        rpm = np.zeros(self.count)
        thrust = np.zeros(self.count)
        tau = thrust_wrench(self.params, np.asarray(x_ned, dtype=float), np.asarray(rpm_command, dtype=float),
                            self.current_ned, self.water_density, rpm, thrust)
        return tau, rpm, thrust
