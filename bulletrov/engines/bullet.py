"""Bullet engine: the vehicle as a PyBullet rigid body (DIRECT mode by default), driven by actuators.

Each step: read the base COM state, convert it to the CO state in ENU/FLU and NED/FRD (the NED
modifier), let :class:`~bulletrov.actuators.fluid_forces.FluidForces` turn the external wrench into the
wrench to apply, apply it at the COM in the world frame, step Bullet once. Bullet's own gravity is zero:
FluidForces applies weight and buoyancy together, from the first step. Bullet integrates the rigid body
(M_RB and its Coriolis/gyroscopic terms) and resolves contacts.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pybullet as pb

from bulletrov._jit import kernel
from bulletrov.actuators.fluid_forces import FluidForces, applied_wrench
from bulletrov.actuators.thrust_forces import thrust_wrench
from bulletrov.engines.base import Engine
from bulletrov.engines import register
from bulletrov.frames import R_FLU_FRD, cross, frd_to_flu, quat_conjugate, quat_from_xyzw, quat_multiply, \
    quat_to_rotation, quat_to_xyzw, skew
from bulletrov.hydro import matvec
from bulletrov.modifiers.ned import state_enu_from_ned, state_ned_from_enu
from bulletrov.urdf import urdf_text
from bulletrov.vehicle import VehicleModel


@kernel
def co_state_enu(pos_com: tuple, orn_com_xyzw: tuple, v_com: tuple, w_world: tuple,
                 com_in_link: np.ndarray, q_link_com: np.ndarray) -> np.ndarray:
    """CO 13-state in ENU/FLU from Bullet's base COM pose and world velocities."""
    q_com = quat_from_xyzw(np.array(orn_com_xyzw))
    q_link = quat_multiply(q_com, quat_conjugate(q_link_com))
    r = quat_to_rotation(q_link)
    offset = matvec(r, com_in_link)  # COM - CO, world
    w = np.array(w_world)
    x = np.empty(13)
    x[0:3] = np.array(pos_com) - offset
    x[3:7] = q_link
    x[7:10] = matvec(r.T, np.array(v_com) - cross(w, offset))
    x[10:13] = matvec(r.T, w)
    return x


@kernel
def com_state_from_co(x_enu: np.ndarray, com_in_link: np.ndarray, q_link_com: np.ndarray) -> tuple:
    """(COM position, COM orientation xyzw, COM linear velocity, angular velocity), world ENU."""
    r = quat_to_rotation(x_enu[3:7])
    offset = matvec(r, com_in_link)
    w = matvec(r, x_enu[10:13].copy())
    pos = x_enu[0:3] + offset
    v = matvec(r, x_enu[7:10].copy()) + cross(w, offset)
    q = quat_to_xyzw(quat_multiply(x_enu[3:7], q_link_com))
    return (pos[0], pos[1], pos[2]), (q[0], q[1], q[2], q[3]), (v[0], v[1], v[2]), (w[0], w[1], w[2])


@kernel
def world_wrench(tau_frd: np.ndarray, x_enu: np.ndarray, com_in_link: np.ndarray) -> tuple:
    """Body wrench FRD at the CO -> (force, torque about the COM), world ENU, as tuples for PyBullet."""
    r = quat_to_rotation(x_enu[3:7])
    f = matvec(r, frd_to_flu(tau_frd[0:3]))
    m_co = matvec(r, frd_to_flu(tau_frd[3:6]))
    m = m_co - cross(matvec(r, com_in_link), f)  # moment about the COM of a force acting at the CO
    return (f[0], f[1], f[2]), (m[0], m[1], m[2])


@kernel
def _bullet_kernel(pos: tuple, orn: tuple, v: tuple, w: tuple, rpm: np.ndarray, wrench: np.ndarray,
                   hbuf: np.ndarray, tbuf: np.ndarray, current_ned: np.ndarray, rho: float,
                   com_in_link: np.ndarray, q_link_com: np.ndarray, out: np.ndarray) -> tuple:
    """Sample into ``out`` and return the (force, torque) to apply at the COM, world ENU."""
    n = rpm.shape[0]
    x_enu = co_state_enu(pos, orn, v, w, com_in_link, q_link_com)
    x_ned = state_ned_from_enu(x_enu)
    out[0:13] = x_ned
    tau_ext = thrust_wrench(tbuf, x_ned, rpm, current_ned, rho, out[13:13 + n], out[13 + n:13 + 2 * n]) + wrench
    out[13 + 2 * n:] = tau_ext
    return world_wrench(applied_wrench(hbuf, x_ned, tau_ext, current_ned), x_enu, com_in_link)


@register("bullet")
class BulletEngine(Engine):
    """One vehicle in a PyBullet world (its own physics client), driven by FluidForces and ThrustForces."""

    name = "bullet"

    def __init__(self, model: VehicleModel, current_ned: np.ndarray, dt: float, gui: bool = False,
                 **_: object) -> None:
        super().__init__(model, current_ned, dt)
        self.fluid = FluidForces(model, self.current_ned)
        self._hbuf = self.fluid.params
        self._tbuf = self.thrusters.params
        self._rho = model.water_density
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        c = self.client
        pb.setGravity(0.0, 0.0, 0.0, physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSubSteps=0, deterministicOverlappingPairs=1,
                                     physicsClientId=c)
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix=f"bulletrov_{model.name}_")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(urdf_text(model))
            self.body = pb.loadURDF(path, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        finally:
            os.unlink(path)
        pb.changeDynamics(self.body, -1, linearDamping=0.0, angularDamping=0.0, maxJointVelocity=1e6,
                          activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c)
        info = pb.getDynamicsInfo(self.body, -1, physicsClientId=c)
        self.com_in_link = np.array(info[3], dtype=float)  # COM in the FLU link frame
        self.q_link_com = quat_from_xyzw(np.array(info[4], dtype=float))  # inertial-frame axes in the link

    # -- state --------------------------------------------------------------------------------------
    def reset(self, x_ned: np.ndarray) -> None:
        x_enu = state_enu_from_ned(np.asarray(x_ned, dtype=float))
        pos, orn, v, w = com_state_from_co(x_enu, self.com_in_link, self.q_link_com)
        pb.resetBasePositionAndOrientation(self.body, pos, orn, physicsClientId=self.client)
        pb.resetBaseVelocity(self.body, v, w, physicsClientId=self.client)

    def state_enu(self) -> np.ndarray:
        """CO state in world ENU / body FLU (Bullet's native frames)."""
        c = self.client
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        v, w = pb.getBaseVelocity(self.body, physicsClientId=c)
        return co_state_enu(pos, orn, v, w, self.com_in_link, self.q_link_com)

    def state_ned(self) -> np.ndarray:
        return state_ned_from_enu(self.state_enu())

    # -- stepping -----------------------------------------------------------------------------------
    def _prepare(self, rpm: np.ndarray, wrench_body: np.ndarray) -> tuple:
        c = self.client
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        v, w = pb.getBaseVelocity(self.body, physicsClientId=c)
        force, torque = _bullet_kernel(pos, orn, v, w, rpm, wrench_body, self._hbuf, self._tbuf,
                                       self.current_ned, self._rho, self.com_in_link, self.q_link_com, self.out)
        return pos, force, torque

    def sample(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        self._prepare(rpm, wrench_body)
        return self.out

    def step(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        pos, force, torque = self._prepare(rpm, wrench_body)
        c = self.client
        pb.applyExternalForce(self.body, -1, force, pos, pb.WORLD_FRAME, physicsClientId=c)
        pb.applyExternalTorque(self.body, -1, torque, pb.WORLD_FRAME, physicsClientId=c)
        pb.stepSimulation(physicsClientId=c)
        return self.out

    def advance(self, rpm: np.ndarray, wrench_body: np.ndarray, n: int, log: np.ndarray, k0: int,
                stride: int) -> None:
        # the body of step() with attribute look-ups hoisted out of the loop
        c, body, frame = self.client, self.body, pb.WORLD_FRAME
        get_pose, get_vel = pb.getBasePositionAndOrientation, pb.getBaseVelocity
        apply_force, apply_torque, step = pb.applyExternalForce, pb.applyExternalTorque, pb.stepSimulation
        args = (rpm, wrench_body, self._hbuf, self._tbuf, self.current_ned, self._rho, self.com_in_link,
                self.q_link_com, self.out)
        out = self.out
        for k in range(k0, k0 + n):
            pos, orn = get_pose(body, physicsClientId=c)
            v, w = get_vel(body, physicsClientId=c)
            force, torque = _bullet_kernel(pos, orn, v, w, *args)
            apply_force(body, -1, force, pos, frame, physicsClientId=c)
            apply_torque(body, -1, torque, frame, physicsClientId=c)
            step(physicsClientId=c)
            if k % stride == 0:
                log[k // stride] = out

    def spatial_inertia_co(self) -> np.ndarray:
        """6x6 spatial inertia of the Bullet body about the CO in body FRD (compare with M_RB)."""
        info = pb.getDynamicsInfo(self.body, -1, physicsClientId=self.client)
        mass = info[0]
        r_q = quat_to_rotation(quat_from_xyzw(np.array(info[4], dtype=float)))
        i_com = r_q @ np.diag(info[2]) @ r_q.T  # about the COM, link FLU axes
        c_frd = R_FLU_FRD @ np.array(info[3])
        i_frd = R_FLU_FRD @ i_com @ R_FLU_FRD.T
        s = skew(c_frd)
        m = np.zeros((6, 6))
        m[:3, :3] = mass * np.eye(3)
        m[:3, 3:] = -mass * s
        m[3:, :3] = mass * s
        m[3:, 3:] = i_frd - mass * s @ s
        return m

    def close(self) -> None:
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None  # type: ignore[assignment]
