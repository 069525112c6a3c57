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
from typing import Sequence

import numpy as np
from bulletrov._pybullet import pb

from bulletrov._jit import inline_kernel, kernel
from bulletrov.actuators.fluid_forces import FluidForces, applied_wrench
from bulletrov.actuators.thrust_forces import command_wrench, kt_thruster_step
from bulletrov.thrusters import MODEL_KT
from bulletrov.actuators.base import Actuator
from bulletrov.engines.base import Engine, RenderWorld, SharedWorld
from bulletrov.frames import cross, flu_to_frd, frd_to_flu, quat_conjugate, quat_from_xyzw, quat_multiply, \
    quat_to_rotation, quat_to_xyzw
from bulletrov.smallmat import matvec
from bulletrov.state import finite_difference_acceleration, velocity_ned
from bulletrov.modifiers.ned import state_enu_from_ned, state_ned_from_enu
from bulletrov.urdf import urdf_text
from bulletrov.vehicle import VehicleModel
from bulletrov.world.bullet import build_world
from bulletrov.world.config import WorldConfig
from bulletrov.world.seabed import Seabed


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
def contact_wrench_frd(x_enu: np.ndarray, points_enu: np.ndarray, forces_enu: np.ndarray) -> np.ndarray:
    """Sum of contact forces (world ENU, at world points) as a body wrench FRD at the CO."""
    r = quat_to_rotation(x_enu[3:7])
    f = np.zeros(3)
    m = np.zeros(3)
    for i in range(points_enu.shape[0]):
        fi = forces_enu[i]
        f += fi
        m += cross(points_enu[i] - x_enu[0:3], fi)
    out = np.empty(6)
    out[0:3] = flu_to_frd(matvec(r.T, f))
    out[3:6] = flu_to_frd(matvec(r.T, m))
    return out


@inline_kernel
def _bullet_state(pos: tuple, orn: tuple, v: tuple, w: tuple, com_in_link: np.ndarray, q_link_com: np.ndarray,
                  out_x: np.ndarray) -> tuple:
    """(x ENU/FLU, x NED/FRD) of the CO from Bullet's COM state; the NED state into the sample."""
    x_enu = co_state_enu(pos, orn, v, w, com_in_link, q_link_com)
    x_ned = state_ned_from_enu(x_enu)
    out_x[:] = x_ned
    return x_enu, x_ned


@inline_kernel
def _bullet_wrench(hbuf: np.ndarray, x_enu: np.ndarray, x_ned: np.ndarray, tau_ext: np.ndarray,
                   current_ned: np.ndarray, tau_contact: np.ndarray, com_in_link: np.ndarray, previous: np.ndarray,
                   dt: float, update: bool, out_tau: np.ndarray, out_accel: np.ndarray) -> tuple:
    """The rest of the sample, and the (force, torque) to apply at the COM, world ENU."""
    out_tau[:] = tau_ext
    finite_difference_acceleration(x_ned, previous, dt, update, out_accel)
    return world_wrench(applied_wrench(hbuf, x_ned, tau_ext, current_ned, tau_contact), x_enu, com_in_link)


@kernel
def _bullet_kernel(pos: tuple, orn: tuple, v: tuple, w: tuple, rpm: np.ndarray, wrench: np.ndarray,
                   hbuf: np.ndarray, tbuf: np.ndarray, current_ned: np.ndarray, rho: float,
                   com_in_link: np.ndarray, q_link_com: np.ndarray, tau_contact: np.ndarray, dt: float,
                   update: bool, previous: np.ndarray, motor: np.ndarray, lag: np.ndarray, out_x: np.ndarray,
                   out_rpm: np.ndarray, out_thrust: np.ndarray, out_tau: np.ndarray, out_accel: np.ndarray) -> tuple:
    """Sample into the ``out_*`` views (:class:`bulletrov.sample.SampleViews`) and return the
    (force, torque) to apply at the COM, world ENU: a vehicle with K_T thrusters (shaft RPM commands)."""
    x_enu, x_ned = _bullet_state(pos, orn, v, w, com_in_link, q_link_com, out_x)
    tau_ext = kt_thruster_step(tbuf, lag, motor, rpm, x_ned, current_ned, rho, update, out_rpm, out_thrust) + wrench
    return _bullet_wrench(hbuf, x_enu, x_ned, tau_ext, current_ned, tau_contact, com_in_link, previous, dt, update,
                          out_tau, out_accel)


@kernel
def _bullet_kernel_command(pos: tuple, orn: tuple, v: tuple, w: tuple, command: np.ndarray, wrench: np.ndarray,
                           hbuf: np.ndarray, tbuf: np.ndarray, current_ned: np.ndarray, rho: float,
                           com_in_link: np.ndarray, q_link_com: np.ndarray, tau_contact: np.ndarray, dt: float,
                           update: bool, previous: np.ndarray, state: np.ndarray, dyn: np.ndarray, out_x: np.ndarray,
                           out_command: np.ndarray, out_thrust: np.ndarray, out_tau: np.ndarray,
                           out_accel: np.ndarray) -> tuple:
    """:func:`_bullet_kernel` for a vehicle with command-model thrusters (a separate kernel, so that a
    K_T vehicle's first run does not compile the command model)."""
    x_enu, x_ned = _bullet_state(pos, orn, v, w, com_in_link, q_link_com, out_x)
    tau_ext = command_wrench(tbuf, dyn, state, command, update, out_command, out_thrust) + wrench
    return _bullet_wrench(hbuf, x_enu, x_ned, tau_ext, current_ned, tau_contact, com_in_link, previous, dt, update,
                          out_tau, out_accel)


class BulletScene(SharedWorld):
    """One PyBullet world (a physics client, DIRECT or GUI) with the static bodies of a world description;
    the vehicles' engines are built on it (``BulletEngine(scene=...)``) and stepped together in lockstep:
    every vehicle's forces, one ``stepSimulation``, every vehicle's contacts (with the world and with
    each other)."""

    def __init__(self, dt: float, world: WorldConfig | None = None, seabed: Seabed | None = None,
                 gui: bool = False, **_: object) -> None:
        super().__init__(dt)
        self.seabed = seabed if seabed is not None else Seabed("none")
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        c = self.client
        pb.setGravity(0.0, 0.0, 0.0, physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSubSteps=0, deterministicOverlappingPairs=1,
                                     physicsClientId=c)
        #: acoustic reflectivity of the world's bodies (sonars), {body id: 0..1}
        self.reflectivity: dict[int, float] = {}
        self.names = build_world(c, world, self.seabed, self.reflectivity) if world is not None else {}
        self.world = world  #: the world description the bodies were built from (renderers draw it)

    def add(self, engine: Engine, name: str) -> None:
        super().add(engine, name)
        assert isinstance(engine, BulletEngine)
        self.names[engine.body] = name
        for e in self.engines:  # every vehicle sees the others as bodies (contacts, rays, overlaps)
            assert isinstance(e, BulletEngine)
            e.world_bodies = {b: n for b, n in self.names.items() if b != e.body}

    def advance(self, inputs: Sequence[tuple[np.ndarray, np.ndarray]], n: int, rows: Sequence[np.ndarray],
                engines: "Sequence[BulletEngine] | None" = None) -> None:
        """``n`` steps of ``engines`` (default: every vehicle added) in lockstep; see
        :meth:`SharedWorld.advance`. A vehicle with a world of its own is stepped here too, alone."""
        if engines is None:
            engines = self.engines  # type: ignore[assignment]
        assert engines is not None
        c, step, all_contacts = self.client, pb.stepSimulation, pb.getContactPoints
        if any(e.actuators for e in engines):  # extra force models follow the state: step by step
            for i in range(n):
                for e, (rpm, wrench) in zip(engines, inputs):
                    e._push(rpm, e.external_wrench(wrench))
                step(physicsClientId=c)
                for e, out in zip(engines, rows):
                    e._after_step()
                    out[i] = e.out
            return
        # the bodies of _push and _after_step with the look-ups hoisted out of the loop
        get_pose, get_vel = pb.getBasePositionAndOrientation, pb.getBaseVelocity
        apply_force, apply_torque, frame = pb.applyExternalForce, pb.applyExternalTorque, pb.WORLD_FRAME
        plans = [(e.body, e._kernel, (rpm, wrench, e._hbuf, e._tbuf, e.current_ned, e._rho, e.com_in_link,
                                      e.q_link_com, e.tau_contact, e.dt, True, e.previous_velocity, e.motor,
                                      e.motor_lag, *e.views), e.out, out)
                 for e, (rpm, wrench), out in zip(engines, inputs, rows)]
        by_body = {e.body: e for e in engines}
        touching: list[BulletEngine] = []  # engines whose contact wrench of the last step is not zero
        k0 = engines[0].k if engines else 0  # every vehicle's step count (they advance together)
        can_touch = any(e.world_bodies for e in engines)  # (open water, one vehicle: no contact query)
        for i in range(n):
            for body, kernel_fn, args, sample, out in plans:
                pos, orn = get_pose(body, physicsClientId=c)
                v, w = get_vel(body, physicsClientId=c)
                force, torque = kernel_fn(pos, orn, v, w, *args)
                apply_force(body, -1, force, pos, frame, physicsClientId=c)
                apply_torque(body, -1, torque, frame, physicsClientId=c)
                out[i] = sample
            step(physicsClientId=c)
            if not can_touch:
                continue
            pts = all_contacts(physicsClientId=c)
            if pts or touching:
                involved = {by_body[b] for p in pts for b in (p[1], p[2]) if b in by_body}
                for e in touching:
                    if e not in involved:
                        e.tau_contact[:] = 0.0
                touching = list(involved)
                for e in touching:
                    e.k = k0 + i
                    e._after_step(pts)
        for e in engines:
            e.k = k0 + n

    def close(self) -> None:
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None  # type: ignore[assignment]


class BulletEngine(Engine):
    """One vehicle in a PyBullet world, driven by FluidForces and ThrustForces: a world of its own, or a
    :class:`BulletScene` shared with other vehicles (``scene``; the scene then steps it)."""

    name = "bullet"
    native_enu = True
    casts_rays = True
    World = BulletScene

    def __init__(self, model: VehicleModel, current_ned: np.ndarray, dt: float, gui: bool = False,
                 world: WorldConfig | None = None, seabed: Seabed | None = None,
                 actuators: Sequence[Actuator] = (), scene: BulletScene | None = None, **_: object) -> None:
        super().__init__(model, current_ned, dt, actuators)
        self.fluid = FluidForces(model, self.current_ned)
        self._hbuf = self.fluid.params
        self._tbuf = self.thrusters.params
        #: the compiled step of this vehicle's thrust model (only that one compiles on a first run)
        self._kernel = _bullet_kernel if model.thrusters.model == MODEL_KT else _bullet_kernel_command
        self._rho = model.water_density
        self._own_scene = scene is None
        self.scene = scene if scene is not None else BulletScene(self.dt, world, seabed, gui)
        self.seabed = self.scene.seabed
        self.client = c = self.scene.client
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
        #: the bodies besides this vehicle, by name: the world's, and the other vehicles' in a shared scene
        self.world_bodies: dict[int, str] = dict(self.scene.names)
        self.reflectivity = self.scene.reflectivity  #: acoustic reflectivity of the world's bodies (sonars)
        self.world = self.scene.world  #: the world description (renderers draw it)
        self.tau_contact = np.zeros(6)  #: contact wrench of the last step, FRD at the CO
        self.k = 0  #: steps taken since the last reset (contacts are logged at t = k dt)

    # -- state --------------------------------------------------------------------------------------
    def reset(self, x_ned: np.ndarray, t: float = 0.0) -> None:
        self.k = int(round(t / self.dt))
        self.tau_contact[:] = 0.0
        self.contacts.clear()
        self.motor[:] = 0.0
        x_enu = state_enu_from_ned(np.asarray(x_ned, dtype=float))
        pos, orn, v, w = com_state_from_co(x_enu, self.com_in_link, self.q_link_com)
        pb.resetBasePositionAndOrientation(self.body, pos, orn, physicsClientId=self.client)
        pb.resetBaseVelocity(self.body, v, w, physicsClientId=self.client)
        self.previous_velocity[:] = velocity_ned(np.asarray(x_ned, dtype=float))

    def render_world(self) -> RenderWorld:
        return RenderWorld(self.client, int(self.body), self.world, self.seabed, self.world_bodies, self.reflectivity)

    def state_enu(self) -> np.ndarray:
        """CO state in world ENU / body FLU (Bullet's native frames)."""
        c = self.client
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        v, w = pb.getBaseVelocity(self.body, physicsClientId=c)
        return co_state_enu(pos, orn, v, w, self.com_in_link, self.q_link_com)

    def state_ned(self) -> np.ndarray:
        return state_ned_from_enu(self.state_enu())

    # -- stepping -----------------------------------------------------------------------------------
    def _prepare(self, rpm: np.ndarray, wrench_body: np.ndarray, update: bool) -> tuple:
        c = self.client
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        v, w = pb.getBaseVelocity(self.body, physicsClientId=c)
        force, torque = self._kernel(pos, orn, v, w, rpm, wrench_body, self._hbuf, self._tbuf,
                                       self.current_ned, self._rho, self.com_in_link, self.q_link_com,
                                       self.tau_contact, self.dt, update, self.previous_velocity, self.motor,
                                       self.motor_lag, *self.views)
        return pos, force, torque

    def _after_step(self, world_points: Sequence[tuple] | None = None) -> None:
        """Contacts of the step just taken: log them, keep their wrench for the next added-mass solve.

        From the world's contact points as Bullet keeps them (``world_points``, or asked for here), not
        from ``getContactPoints(bodyA=...)``: that one swaps the bodies of a contact in which this body is
        B and flips the normal but not the friction directions, which gave the second of two touching
        vehicles the friction of the first with the wrong sign. The force on body B is minus the force on A."""
        self.k += 1
        if world_points is None:
            world_points = pb.getContactPoints(physicsClientId=self.client)
        body = self.body
        pts = [p for p in world_points if p[1] == body or p[2] == body]
        if not pts:
            if self.tau_contact.any():
                self.tau_contact[:] = 0.0
            return
        n = len(pts)
        where = np.empty((n, 3))  # on the vehicle, world ENU
        forces = np.empty((n, 3))  # on the vehicle, world ENU
        t = self.k * self.dt
        for j, p in enumerate(pts):
            on_a = [p[9] * p[7][i] + p[10] * p[11][i] + p[12] * p[13][i] for i in range(3)]  # force on body A
            if p[1] == body:
                where[j], forces[j], other, on_other = p[5], on_a, p[2], p[6]
            else:
                where[j], forces[j], other, on_other = p[6], [-f for f in on_a], p[1], p[5]
            self.contacts.append((t, other, on_other[1], on_other[0], -on_other[2], p[9]))
        self.tau_contact[:] = contact_wrench_frd(self.state_enu(), where, forces)

    def raycast_ned(self, origins_ned: np.ndarray, directions_ned: np.ndarray, max_range: float) -> np.ndarray:
        """Ranges [m] along unit NED rays to the first world body (the vehicle itself excluded); nan = none."""
        starts = np.column_stack([origins_ned[:, 1], origins_ned[:, 0], -origins_ned[:, 2]])
        dirs = np.column_stack([directions_ned[:, 1], directions_ned[:, 0], -directions_ned[:, 2]])
        ranges = np.full(len(starts), np.nan)
        offset = np.zeros(len(starts))
        todo = list(range(len(starts)))
        for _ in range(4):  # re-cast past the vehicle's own geometry if a ray starts inside it
            if not todo:
                break
            a = starts[todo] + dirs[todo] * offset[todo, None]
            b = starts[todo] + dirs[todo] * max_range
            hits = pb.rayTestBatch(a.tolist(), b.tolist(), physicsClientId=self.client)
            again = []
            for i, h in zip(todo, hits):
                if h[0] < 0:
                    continue
                r = offset[i] + h[2] * (max_range - offset[i])
                if h[0] == self.body:
                    offset[i] = r + 1e-3
                    again.append(i)
                else:
                    ranges[i] = r
            todo = again
        return ranges

    def overlaps(self) -> list[tuple[str, float]]:
        found = []
        for body, name in self.world_bodies.items():
            pts = pb.getClosestPoints(bodyA=self.body, bodyB=body, distance=0.0, physicsClientId=self.client)
            depth = max((-p[8] for p in pts), default=0.0)
            if depth > 0.0:
                found.append((name, float(depth)))
        return sorted(found, key=lambda item: -item[1])

    def contact_body_name(self, body_id: int) -> str:
        return self.world_bodies.get(body_id, f"body_{body_id}")

    def _sample(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        self._prepare(rpm, wrench_body, False)
        return self.out

    def _push(self, rpm: np.ndarray, wrench_body: np.ndarray) -> None:
        """Sample into :attr:`out` and apply this step's forces (the world is stepped by whoever owns it)."""
        pos, force, torque = self._prepare(rpm, wrench_body, True)
        c = self.client
        pb.applyExternalForce(self.body, -1, force, pos, pb.WORLD_FRAME, physicsClientId=c)
        pb.applyExternalTorque(self.body, -1, torque, pb.WORLD_FRAME, physicsClientId=c)

    def _step(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        if not self._own_scene:
            raise RuntimeError("a vehicle of a shared scene is stepped by the scene")
        self._push(rpm, wrench_body)
        pb.stepSimulation(physicsClientId=self.client)
        if self.world_bodies:
            self._after_step()
        else:
            self.k += 1
        return self.out

    def _advance(self, rpm: np.ndarray, wrench_body: np.ndarray, n: int, rows: np.ndarray) -> None:
        """A world of its own: its scene's lockstep loop over this one vehicle."""
        if not self._own_scene:
            if n:
                raise RuntimeError("a vehicle of a shared scene is stepped by the scene")
            return
        self.scene.advance([(rpm, wrench_body)], n, [rows], engines=[self])

    def close(self) -> None:
        """Disconnect the world when it is this vehicle's own (a shared scene is closed by its owner)."""
        if self._own_scene:
            self.scene.close()
        self.client = None  # type: ignore[assignment]
