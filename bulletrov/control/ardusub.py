"""ArduSub-style pilot control: forward, lateral, throttle and yaw sticks in [-1, 1] mixed to the
thrusters by ArduSub's motor factor table, with the depth and heading hold of its ALT_HOLD mode.

The mixer is ArduSub's ``AP_Motors6DOF::output_armed_stabilizing_vectored_6dof``: per motor i,

    rpt_i = roll f_roll,i + pitch f_pitch,i + throttle f_throttle,i     (the vertical group)
    yfl_i = yaw f_yaw,i + forward f_forward,i + lateral f_lateral,i      (the horizontal group)
    out_i = clip(dir_i (rpt_i / max(1, max_j |rpt_j|) + yfl_i / max(1, max_j |yfl_j|)), -1, 1)

(each group scaled down only when it saturates), with ``dir_i`` ArduSub's MOT_n_DIRECTION.

The holds are closed on the navigation (``nav``: the truth or an estimator's state; the depth from a
depth sensor when one is named), as ArduSub closes them on its depth sensor and AHRS. They compute body
forces and moments with PIDs placed on the vehicle model (:mod:`bulletrov.control.tuning`) and turn them
into stick values by the wrench a full stick gives through the mixer. While the throttle stick is out
of its dead zone the pilot's throttle goes through (plus the hold's integral, the "hover" thrust) and
the depth target follows the vehicle; when it returns to centre the depth of that moment is held. The
yaw stick commands a yaw rate; centred, the heading of that moment is held. Roll and pitch are held
level, and the roll and pitch moments that the horizontal thrusters' offset from the CO gives with
the yaw, forward and lateral sticks are cancelled by the vertical group (feed-forward through the
full-stick wrenches, as ArduSub's forward-vertical coupling factor does for the forward stick). Forward
and lateral go straight to the mixer, as in ArduSub.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bulletrov.control import tuning
from bulletrov.control.allocation import ThrustAllocator
from bulletrov.control.controllers import Pid, _rounded
from bulletrov.control.messages import PilotCommand
from bulletrov.control.module import Module, ModuleContext
from bulletrov.control.params import ArduSubParams, PilotParams
from bulletrov.frames import wrap_angle

#: ArduSub's factors of the vectored_6dof frame (BlueROV2 Heavy), per motor: roll, pitch, yaw, throttle,
#: forward, lateral
VECTORED_6DOF = np.array([
    [0, 0, 1, 0, -1, 1],
    [0, 0, -1, 0, -1, -1],
    [0, 0, -1, 0, 1, 1],
    [0, 0, 1, 0, 1, -1],
    [1, -1, 0, -1, 0, 0],
    [-1, -1, 0, -1, 0, 0],
    [1, 1, 0, -1, 0, 0],
    [-1, 1, 0, -1, 0, 0],
], dtype=float)
ROLL, PITCH, YAW, THROTTLE, FORWARD, LATERAL = range(6)
#: body wrench axis (X Y Z K M N) each input drives and its sign: throttle + is up, -Z
INPUT_AXES = ((ROLL, 3, 1.0), (PITCH, 4, 1.0), (YAW, 5, 1.0), (THROTTLE, 2, -1.0), (FORWARD, 0, 1.0),
              (LATERAL, 1, 1.0))


def mix(inputs: np.ndarray, factors: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """(N,) motor outputs in [-1, 1] for ``inputs`` = (roll, pitch, yaw, throttle, forward, lateral),
    ArduSub's two-group normalisation (see the module docstring)."""
    u = np.asarray(inputs, dtype=float)
    rpt = factors[:, [ROLL, PITCH, THROTTLE]] @ u[[ROLL, PITCH, THROTTLE]]
    yfl = factors[:, [YAW, FORWARD, LATERAL]] @ u[[YAW, FORWARD, LATERAL]]
    rpt = rpt / max(1.0, float(np.abs(rpt).max(initial=0.0)))
    yfl = yfl / max(1.0, float(np.abs(yfl).max(initial=0.0)))
    return np.clip(directions * (rpt + yfl), -1.0, 1.0)


def motor_directions(factors: np.ndarray, allocation: np.ndarray) -> np.ndarray:
    """(N,) +1 / -1 per motor: the sign that makes a positive output of motor i push the way its factors
    ask (forward +X, lateral +Y, throttle up -Z, roll +K, pitch +M, yaw +N): the sign of the wanted
    wrench direction dotted with the motor's allocation column [d; r x d]."""
    out = np.ones(factors.shape[0])
    for i in range(factors.shape[0]):
        want = np.zeros(6)
        for k, axis, sign in INPUT_AXES:
            want[axis] = sign * factors[i, k]
        dot = float(want @ allocation[:, i])
        out[i] = -1.0 if dot < 0.0 else 1.0
    return out


def full_stick_wrenches(factors: np.ndarray, directions: np.ndarray, allocation: np.ndarray,
                        thrust: np.ndarray) -> np.ndarray:
    """(6, 6) column k: the body wrench of input k at full stick alone (the others centred), each motor
    giving ``thrust`` [N] times its output."""
    out = np.zeros((6, 6))
    for k in range(6):
        u = np.zeros(6)
        u[k] = 1.0
        out[:, k] = allocation @ (mix(u, factors, directions) * thrust)
    return out


class Pilot(Module):
    """Replays pilot sticks (``schedule``: from each ``t`` on, those sticks) on ``pilot``."""

    type_name = "pilot"
    stage = 10
    outputs = {"pilot": "pilot"}
    Params = PilotParams

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        now = PilotCommand()
        for s in self.settings.schedule:
            if s.t <= t + 1e-9:
                now = PilotCommand(float(s.forward), float(s.lateral), float(s.throttle), float(s.yaw))
        return {"pilot": now}


class ArduSub(Module):
    """ArduSub's mixing and MANUAL / STABILIZE / ALT_HOLD modes (see the module docstring). Reads
    ``pilot`` (a :class:`~bulletrov.control.messages.PilotCommand` or four numbers; nothing yet: sticks
    centred) and ``nav``; publishes the thruster commands on ``rpm`` and the stick values it mixed
    (roll, pitch, yaw, throttle, forward, lateral) on ``sticks``."""

    type_name = "ardusub"
    stage = 40
    inputs = {"pilot": "pilot", "nav": "nav/truth"}
    outputs = {"rpm": "rpm/ardusub", "sticks": "ardusub/sticks"}
    Params = ArduSubParams

    @classmethod
    def input_ports(cls, entry: dict[str, Any]) -> dict[str, str]:
        ports = dict(cls.inputs)
        sensor = cls.entry_param(entry, "depth_sensor")
        if isinstance(sensor, str):
            ports["depth"] = sensor
        return ports

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        v = context.vehicle
        if v is None:
            raise ValueError("the ArduSub mixer needs the vehicle model")
        p = self.settings
        n = v.n_thrusters
        self.factors = np.array(p.factors, dtype=float) if p.factors is not None else VECTORED_6DOF
        if self.factors.shape != (n, 6):
            raise ValueError(f"{self.factors.shape[0]} rows of mixing factors for {n} thrusters (the built-in "
                             "table is ArduSub's vectored_6dof, 8 thrusters: give factors)")
        allocation = v.thrusters.allocation
        self.directions = np.array(p.directions, dtype=float) if p.directions is not None else \
            motor_directions(self.factors, allocation)
        if self.directions.shape != (n,):
            raise ValueError(f"{self.directions.shape[0]} directions for {n} thrusters")
        self.allocator = ThrustAllocator(v.thrusters, v.water_density, 0.0)
        lo, hi = tuning.thruster_limits(v.thrusters, v.water_density)
        self.thrust = np.minimum(-lo, hi)  #: [N] per thruster at full output, both ways
        self.full = full_stick_wrenches(self.factors, self.directions, allocation, self.thrust)
        self.command_limit = np.asarray(v.thrusters.command_limit, dtype=float)
        self.settings = self.settings.model_copy(update={"directions": [int(d) for d in self.directions]})
        self._gains(v)
        ini = context.start
        self.depth_target: float | None = None  #: the depth measured at the first tick, then the pilot's
        self.heading_target = float(ini.yaw)
        self._last_t: float | None = None

    def _gains(self, vehicle: Any) -> None:
        """Depth, heading, roll and pitch PIDs: given gains win, the rest placed on the vehicle's axes
        with the force a full stick gives."""
        d = self.settings.design
        axes = tuning.vehicle_axes(vehicle, float(d.speed))
        cap = tuning.bandwidth_cap(vehicle, self.context.rate)
        steps = {"depth": float(d.position_step), "heading": math.radians(d.heading_step_deg),
                 "roll": math.radians(d.attitude_step_deg), "pitch": math.radians(d.attitude_step_deg)}
        wrench_of = {"depth": (2, THROTTLE), "heading": (5, YAW), "roll": (3, ROLL), "pitch": (4, PITCH)}
        update = {}
        self.pid: dict[str, Pid] = {}
        for key, (axis, stick) in wrench_of.items():
            have = getattr(self.settings.gains, key)
            a = axes[axis]
            force = abs(float(self.full[axis, stick]))
            design = tuning.Design(float(d.damping_ratio), float(d.integral_ratio), float(d.thrust_share),
                                   steps[key], cap)
            got = tuning.design_pid(tuning.Axis(a.mass, a.damping, force, a.stiffness), design, float(d.integral_share)) \
                if force > 0.0 else tuning.PidGains(0.0, 0.0, 0.0, 0.0, 0.0)
            fill = {k: _rounded(got.integral_limit if k == "limit" else getattr(got, k))
                    for k in ("kp", "kd", "ki", "limit") if getattr(have, k) is None}
            g = have.model_copy(update=fill)
            update[key] = g
            self.pid[key] = Pid(g.kp, g.ki, g.kd, g.limit)
        self.settings = self.settings.model_copy(
            update={"gains": self.settings.gains.model_copy(update=update)})

    def _dt(self, t: float) -> float:
        dt = self.context.dt if self._last_t is None else t - self._last_t
        self._last_t = t
        return dt

    def _depth(self, nav: Any, inputs: dict[str, Any]) -> float:
        msg = inputs.get("depth")
        if msg is not None and self.settings.depth_sensor is not None:
            _, values, valid = msg
            if valid:
                return float(np.ravel(values["depth"])[0])
        return float(nav.p_ned[2])

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        nav = inputs.get("nav")
        if nav is None:
            return {}
        p = self.settings
        pilot = PilotCommand.of(inputs["pilot"]) if inputs.get("pilot") is not None else PilotCommand()
        dt = self._dt(t)
        u = np.zeros(6)
        u[FORWARD], u[LATERAL] = pilot.forward, pilot.lateral
        if p.mode == "manual":
            u[THROTTLE], u[YAW] = pilot.throttle, pilot.yaw
        else:
            u[ROLL] = self._stick(3, ROLL, self.pid["roll"](float(nav.euler[0]), float(nav.nu[3]), dt))
            u[PITCH] = self._stick(4, PITCH, self.pid["pitch"](float(nav.euler[1]), float(nav.nu[4]), dt))
            if abs(pilot.yaw) > p.deadzone:  # a yaw rate from the stick; the heading follows the vehicle
                rate = pilot.yaw * math.radians(p.yaw_rate_deg)
                yaw_pid = self.pid["heading"]
                u[YAW] = self._stick(5, YAW, -yaw_pid.kd * (float(nav.nu[5]) - rate) - yaw_pid.ki * yaw_pid.integral)
                self.heading_target = nav.yaw
            else:
                u[YAW] = self._stick(5, YAW, self.pid["heading"](wrap_angle(nav.yaw - self.heading_target),
                                                                 float(nav.nu[5]), dt))
            depth = self._depth(nav, inputs)
            if self.depth_target is None:
                self.depth_target = depth
            hold = self.pid["depth"]
            if p.mode == "stabilize" or abs(pilot.throttle) > p.deadzone:
                # the pilot's throttle plus the hold's hover share; the target follows the vehicle
                u[THROTTLE] = pilot.throttle + (self._stick(2, THROTTLE, -hold.ki * hold.integral)
                                                if p.mode == "alt_hold" else 0.0)
                self.depth_target = depth
            else:
                roll, pitch = float(nav.euler[0]), float(nav.euler[1])
                z_rate = (-math.sin(pitch) * nav.nu[0] + math.cos(pitch) * math.sin(roll) * nav.nu[1]
                          + math.cos(pitch) * math.cos(roll) * nav.nu[2])
                u[THROTTLE] = self._stick(2, THROTTLE, hold(depth - self.depth_target, float(z_rate), dt))
        if p.mode != "manual":  # cancel the roll and pitch moments of the horizontal group (its thrusters
            # sit off the CO), as ArduSub's forward-vertical coupling factor does
            for axis, stick in ((3, ROLL), (4, PITCH)):
                coupled = float(self.full[axis, [YAW, FORWARD, LATERAL]] @ u[[YAW, FORWARD, LATERAL]])
                u[stick] += self._stick(axis, stick, -coupled)
        u = np.clip(u, -1.0, 1.0)
        out = mix(u, self.factors, self.directions)
        if p.linearise_thrust:
            nu = nav.nu
            command = self.allocator.commands(out * self.thrust, nu)
        else:
            command = out * self.command_limit
        return {"rpm": command, "sticks": u}

    def _stick(self, axis: int, stick: int, wrench: float) -> float:
        """The stick value whose full-stick wrench gives ``wrench`` on ``axis`` (0 if it gives none)."""
        full = float(self.full[axis, stick])
        return float(np.clip(wrench / full, -1.0, 1.0)) if abs(full) > 1e-12 else 0.0
