"""BatchedEngine: N vehicles of one vehicle file stepped together by the reference model.

The state lives in arrays of shape (N, ...) (:attr:`BatchedEngine.x` (N, 13) NED/FRD CO states,
:attr:`motor` the thruster states); each vehicle has its own parameters (a row of the packed hydro and
thruster buffers, so domain randomisation changes a vehicle's mass, added mass, damping, CG, thrust
factors and current), and :meth:`advance` steps every active vehicle ``n`` times in one compiled
kernel parallel over the cores (:mod:`bulletrov.batched_physics`). A vehicle with the vehicle file's
parameters follows :class:`~bulletrov.engines.reference.ReferenceEngine` (Euler) bit for bit.

It is not one of the single-vehicle engines of ``engine:`` (no sensors, no control modules, no
observers): drivers that run many copies of a scenario at once use it (``bulletrov.gym``'s vector
environments, ``bulletrov batch --engine batched``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from bulletrov import batched_physics as bp
from bulletrov._jit import ahead
from bulletrov.frames import quat_normalize
from bulletrov.hydro import HydroParams, pack_hydro
from bulletrov.thrusters import MODEL_KT, discrete_dynamics, motor_params, pack_thrusters
from bulletrov.vehicle import VehicleModel

#: stiffness [N/m] and damping [N s/m] per kg of mass of the flat-bottom penalty contact: a 460 kg
#: vehicle sinks ~1 mm under 5 N (k = 2e3 m N/m) and the contact is about critically damped
BOTTOM_STIFFNESS_PER_KG = 2000.0
BOTTOM_DAMPING_PER_KG = 90.0


class BatchedEngine:
    """``n`` copies of ``model`` stepped together at ``dt`` [s] (explicit Euler, the reference engine's
    method 1), each with the current ``current_ned`` [m/s NED] until :meth:`set_current`.

    ``bottom_depth``: a flat bottom at this depth [m] (NED down), felt as a penalty contact at the
    hull's lowest point (see :mod:`bulletrov.batched_physics`); None: open water.
    """

    name = "batched"

    def __init__(self, model: VehicleModel, n: int, dt: float, current_ned: Sequence[float] = (0.0, 0.0, 0.0),
                 bottom_depth: float | None = None) -> None:
        if int(n) < 1:
            raise ValueError(f"n: expected at least one vehicle, got {n!r}")
        self.model = model
        self.n = int(n)
        self.dt = float(dt)
        self.rho = float(model.water_density)
        nt = model.n_thrusters
        self.n_thrusters = nt
        self._hydro0 = pack_hydro(model.hydro)
        self._thr0 = pack_thrusters(model.thrusters)
        if model.thrusters.model == MODEL_KT:
            tc = model.thruster_time_constant if len(model.thruster_time_constant) == nt else np.zeros(nt)
            lag0 = motor_params(tc, model.thrusters.max_rpm, self.dt)
            self.motor_size = nt
        else:
            num, den = model.thruster_dynamics if model.thruster_dynamics is not None else (None, None)
            lag0 = discrete_dynamics(num, den, self.dt)
            self.motor_size = nt * int(lag0[0])
        self.hydro = np.ascontiguousarray(np.tile(self._hydro0, (self.n, 1)))  #: (N, 200) pack_hydro rows
        self.thr = np.ascontiguousarray(np.tile(self._thr0, (self.n, 1)))  #: (N, T) pack_thrusters rows
        self.lag = np.ascontiguousarray(np.tile(lag0, (self.n, 1)))  #: (N, L) thruster dynamics
        self.gain = np.ones((self.n, nt))  #: (N, n_thr) thrust factors (1: the vehicle file's)
        self.bottom = np.zeros((self.n, 4))  #: (N, 4) [on, depth, stiffness, damping] of the bottom contact
        if bottom_depth is not None:
            m = float(model.hydro.mass)
            self.bottom[:] = [1.0, float(bottom_depth), BOTTOM_STIFFNESS_PER_KG * m, BOTTOM_DAMPING_PER_KG * m]
        self.current = np.ascontiguousarray(np.tile(np.asarray(current_ned, dtype=float), (self.n, 1)))
        self.x = np.zeros((self.n, 13))  #: (N, 13) NED/FRD CO states
        self.x[:, 3] = 1.0
        self.motor = np.zeros((self.n, max(self.motor_size, 1)))  #: thruster states (N, M)
        self.applied = np.zeros((self.n, nt))  #: (N, n_thr) applied command of the last step
        self.thrust = np.zeros((self.n, nt))  #: (N, n_thr) thrust [N] of the last step
        self._all = np.ones(self.n, dtype=np.bool_)
        self._sparse = bp.sparsity(self.hydro, self.thr)
        #: the kernel: parallel over the cores from PARALLEL_MIN vehicles on
        self._kernel = bp.advance if self.n >= bp.PARALLEL_MIN else bp.advance_serial
        ahead(self._kernel, self.hydro, self.thr, self.lag, self.gain, self.bottom, self._sparse, self.x, self.motor,
              self.applied, np.zeros((self.n, 6)), self.current, 1.0, 1.0, 1, self._all, self.applied, self.thrust)

    # -- state --------------------------------------------------------------------------------------
    def reset(self, x_ned: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Vehicles ``mask`` (all by default) to the 13-state(s) ``x_ned`` ((13,) or (N, 13), rows of
        the masked vehicles), quaternion normalised, thrusters at rest."""
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        x = np.array(x_ned, dtype=float)
        rows = np.broadcast_to(x, (len(idx), 13)) if x.ndim == 1 else x
        for j, i in enumerate(idx):
            r = np.array(rows[j], dtype=float)
            r[3:7] = quat_normalize(np.ascontiguousarray(r[3:7]))
            self.x[i] = r
        self.motor[idx] = 0.0

    def set_current(self, current_ned: np.ndarray, mask: np.ndarray | None = None) -> None:
        """The current [m/s NED] of the vehicles ``mask`` ((3,) or a row each)."""
        if mask is None:
            self.current[:] = current_ned
        else:
            self.current[mask] = current_ned

    def set_vehicle(self, i: int, hydro: HydroParams, loss_forward: np.ndarray | None = None,
                    loss_reverse: np.ndarray | None = None, gain: np.ndarray | None = None) -> None:
        """Vehicle ``i``'s own parameters: its HydroParams (mass, added mass, damping, CG, ...) and
        thrust-loss factors / gains per thruster (None: the vehicle file's)."""
        self.hydro[i] = pack_hydro(hydro)
        nt = self.n_thrusters
        lf = 3 + nt + 8
        self.thr[i] = self._thr0
        if loss_forward is not None:
            self.thr[i, lf:lf + nt] = loss_forward
        if loss_reverse is not None:
            self.thr[i, lf + nt:lf + 2 * nt] = loss_reverse
        self.gain[i] = 1.0 if gain is None else gain
        self._dirty = True

    def restore_vehicle(self, i: int) -> None:
        """Vehicle ``i`` back to the vehicle file's parameters."""
        self.hydro[i] = self._hydro0
        self.thr[i] = self._thr0
        self.gain[i] = 1.0
        self._dirty = True

    _dirty = False

    def set_dirty(self) -> None:
        """The parameter rows were written directly: recompute what depends on them before the next step."""
        self._dirty = True

    # -- stepping -----------------------------------------------------------------------------------
    def advance(self, command: np.ndarray, wrench_body: np.ndarray | None = None, n: int = 1,
                active: np.ndarray | None = None) -> None:
        """``n`` steps of the ``active`` vehicles (all by default) with their commands (N, n_thr) (RPM,
        or normalised commands of the ``command`` model) and external wrenches (N, 6) [N, N m] held."""
        if self._dirty:
            self._sparse = bp.sparsity(self.hydro, self.thr)
            self._dirty = False
        cmd = np.ascontiguousarray(command, dtype=float)
        w = np.zeros((self.n, 6)) if wrench_body is None else np.ascontiguousarray(
            np.broadcast_to(np.asarray(wrench_body, dtype=float), (self.n, 6)))
        act = self._all if active is None else np.ascontiguousarray(active, dtype=np.bool_)
        self._kernel(self.hydro, self.thr, self.lag, self.gain, self.bottom, self._sparse, self.x, self.motor, cmd, w,
                     self.current, self.rho, self.dt, int(n), act, self.applied, self.thrust)
