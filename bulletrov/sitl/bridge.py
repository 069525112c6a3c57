"""The bridge: a run of bulletrov as ArduPilot SITL's JSON physics backend, in lockstep.

Each servo packet from SITL is one frame: its PWM values become the thrusters' commands
(:class:`~bulletrov.sitl.servos.ServoMap`), the simulation steps one frame period (the nearest whole
number of physics steps, at least one), and the reply carries the state at the new time: position and
velocity NED from home (the scenario's origin, at the sea surface), the attitude quaternion body FRD ->
NED, the IMU's specific force and rate from the scenario's IMU sensor (its mount, noise and bias; its
newest measurement, taken at the start of the last step), rangefinders from the altimeter and the DVL's
altitude. Without packets nothing steps: SITL's clock and bulletrov's stand still together. A packet
with the frame count of the last one (SITL re-sends when a reply is late) is answered again without a
step. Anything else on the port is counted and ignored.
"""

from __future__ import annotations

import math
import socket
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from bulletrov.errors import BulletrovError
from bulletrov.sitl.protocol import Refused, ServoPacket, parse_servo_packet, state_reply, steps_per_frame
from bulletrov.sitl.servos import ServoMap

if TYPE_CHECKING:
    from bulletrov.sensors.base import Sensor
    from bulletrov.simulation import Simulation

MAX_DATAGRAM = 2048


class NoSitl(BulletrovError):
    """Nothing sent a servo packet within the first-packet timeout."""


@dataclass
class BridgeStats:
    """What the bridge saw and what it cost (``sitl`` in the run's summary)."""

    frames: int = 0  #: servo packets that stepped the simulation
    repeated: int = 0  #: packets with the last frame count, answered again without a step
    malformed: int = 0  #: SITL's magic, wrong length or frame rate
    foreign: int = 0  #: not SITL's at all
    restarts: int = 0  #: frame count went backwards (SITL restarted)
    frame_rate_hz: int | None = None  #: SITL's last frame rate
    steps_per_frame: int | None = None
    bridge_s: float = 0.0  #: wall time per frame outside the simulation's steps, summed [s]
    step_s: float = 0.0  #: wall time in the simulation's steps [s]
    ended: str = ""  #: why the bridge stopped
    refusals: list[str] = field(default_factory=list)  #: the first few reasons, for the log

    def as_dict(self) -> dict[str, Any]:
        per = (lambda x: x / self.frames * 1e6 if self.frames else None)
        return {"frames": self.frames, "repeated": self.repeated, "malformed": self.malformed,
                "foreign": self.foreign, "restarts": self.restarts, "frame_rate_hz": self.frame_rate_hz,
                "steps_per_frame": self.steps_per_frame, "bridge_us_per_frame": per(self.bridge_s),
                "step_us_per_frame": per(self.step_s), "ended": self.ended, "refused": self.refusals}


def open_socket(port: int, host: str = "127.0.0.1") -> socket.socket:
    """The UDP socket SITL sends to (bound to loopback)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, port))
    return sock


class Bridge:
    """One vehicle answering one SITL instance on ``sock`` (see the module docstring).

    Parameters
    ----------
    run
        What steps: the run (a :class:`~bulletrov.simulation.Simulation` or a
        :class:`~bulletrov.fleet.Fleet`: ``step``, ``dt``, ``t``, ``done``).
    sock
        The UDP socket this vehicle's SITL sends to.
    servo_map
        SITL's servo outputs to the vehicle's thruster commands.
    imu
        The IMU sensor whose measurements SITL gets (it must measure at every physics step).
    rangefinders
        (sensor, output) per ``rng_N``, in order: the altimeter's ``altitude``, the DVL's ``altitude``.
    vehicle
        The vehicle (``set_rpm``, ``engine``); None: ``run`` itself (one vehicle).
    """

    def __init__(self, run: Any, sock: socket.socket, servo_map: ServoMap, imu: "Sensor",
                 rangefinders: list[tuple["Sensor", str]], vehicle: Any = None) -> None:
        self.sim = run
        self.vehicle = vehicle if vehicle is not None else run
        self.sock = sock
        self.map = servo_map
        self.imu = imu
        self.rangefinders = rangefinders
        self.stats = BridgeStats()
        self._last_count: int | None = None
        self._reply: bytes | None = None
        self._pwm: tuple[int, ...] | None = None
        self._engine = self.vehicle.engine

    @property
    def started(self) -> bool:
        """A servo packet has stepped the simulation."""
        return self.stats.frames > 0

    def serve(self, first_timeout_s: float, idle_timeout_s: float) -> str:
        """Answer packets until SITL stops sending for ``idle_timeout_s`` after the first frame
        (returns ``"ended"``) or the scenario's duration is reached (``"done"``). :class:`NoSitl` when
        nothing arrives within ``first_timeout_s``."""
        sock, sim = self.sock, self.sim
        while True:
            sock.settimeout(idle_timeout_s if self.started else first_timeout_s)
            try:
                data, addr = sock.recvfrom(MAX_DATAGRAM)
            except socket.timeout:
                if not self.started:
                    raise NoSitl(f"no servo packet from ArduSub SITL within {first_timeout_s:g} s") from None
                self.stats.ended = f"no packet for {idle_timeout_s:g} s"
                return "ended"
            if self.handle(data, addr) and sim.done:
                self.stats.ended = "the scenario's duration"
                return "done"

    def handle(self, data: bytes, addr: Any) -> bool:
        """One datagram: a new frame steps and is answered (True); a repeat is answered again; anything
        else is counted (False for both)."""
        t0 = time.perf_counter()
        packet = self.accept(data, addr)
        if packet is None:
            return False
        n = self.apply(packet)
        t1 = time.perf_counter()
        self.sim.step(n)
        t2 = time.perf_counter()
        self.answer(addr)
        stats = self.stats
        stats.step_s += t2 - t1
        stats.bridge_s += (t1 - t0) + (time.perf_counter() - t2)
        return True

    def accept(self, data: bytes, addr: Any) -> ServoPacket | None:
        """The datagram's new frame; None for a repeat (answered again at once) or a refused one (counted)."""
        packet = parse_servo_packet(data)
        stats = self.stats
        if isinstance(packet, Refused):
            if packet.kind == "malformed":
                stats.malformed += 1
            else:
                stats.foreign += 1
            if len(stats.refusals) < 5:
                stats.refusals.append(f"{packet.kind}: {packet.reason}")
            return None
        if packet.frame_count == self._last_count and self._reply is not None:
            stats.repeated += 1
            self.sock.sendto(self._reply, addr)
            return None
        if self._last_count is not None and packet.frame_count < self._last_count:
            stats.restarts += 1
        self._last_count = packet.frame_count
        return packet

    def apply(self, packet: ServoPacket) -> int:
        """The frame's thruster commands set; returns its physics steps."""
        n = self._steps(packet)
        if packet.pwm_us != self._pwm:  # (servos often hold still: disarmed, or steady)
            self._pwm = packet.pwm_us
            self.vehicle.set_rpm(self.map.commands(packet.pwm_us))
        return n

    def answer(self, addr: Any) -> None:
        """After the frame's steps: the reply to SITL."""
        self._reply = self.reply()
        self.sock.sendto(self._reply, addr)
        self.stats.frames += 1

    def _steps(self, packet: ServoPacket) -> int:
        stats = self.stats
        if packet.frame_rate_hz != stats.frame_rate_hz:
            stats.frame_rate_hz = packet.frame_rate_hz
            stats.steps_per_frame = steps_per_frame(packet.frame_rate_hz, self.sim.dt)
        assert stats.steps_per_frame is not None
        return stats.steps_per_frame

    def reply(self) -> bytes:
        """The state at the simulation's time, as SITL reads it."""
        x = self._engine.state_ned().tolist()
        q = x[3:7]
        v_ned = rotate(q, x[7:10])
        meas = self.imu.last_delivered
        if meas is None:
            raise BulletrovError("the IMU has not measured yet")
        values = meas[1]
        ranges: list[float | None] = []
        for sensor, output in self.rangefinders:
            m = sensor.last_delivered
            r = float(m[1][output][0]) if m is not None and m[2] else math.nan
            ranges.append(r if math.isfinite(r) else None)
        return state_reply(self.vehicle.t, values["angular_rate"].tolist(), values["specific_force"].tolist(), x[0:3],
                           v_ned, q, ranges)


def rotate(q: list[float], v: list[float]) -> list[float]:
    """``v`` rotated by the unit quaternion ``q`` (w, x, y, z): R(q) v, in plain floats (a 3-vector a frame
    costs less so than through NumPy)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 (q_vec x v); v' = v + w t + q_vec x t
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return [vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx)]


def serve_fleet(run: Any, bridges: list[Bridge], first_timeout_s: float, idle_timeout_s: float) -> str:
    """Several vehicles in one world, one SITL each (``bridges`` in the run's vehicle order): the world
    steps a frame once every SITL has sent its new frame (lockstep with all of them), each answered
    with its vehicle's state. Returns as :meth:`Bridge.serve`; :class:`NoSitl` names the instance that
    never sent."""
    import selectors

    sel = selectors.DefaultSelector()
    for b in bridges:
        b.sock.setblocking(False)
        sel.register(b.sock, selectors.EVENT_READ, b)
    pending: dict[int, tuple[ServoPacket, Any]] = {}
    started = False
    while True:
        ready = sel.select(idle_timeout_s if started else first_timeout_s)
        if not ready:
            if not started:
                silent = [i for i, b in enumerate(bridges) if i not in pending]
                raise NoSitl(f"no servo packet from ArduSub SITL of vehicle {silent[0] + 1} (port "
                             f"{bridges[silent[0]].sock.getsockname()[1]}) within {first_timeout_s:g} s")
            for b in bridges:
                b.stats.ended = f"no packet for {idle_timeout_s:g} s"
            return "ended"
        for key, _ in ready:
            b = key.data
            i = bridges.index(b)
            while True:
                try:
                    data, addr = b.sock.recvfrom(MAX_DATAGRAM)
                except BlockingIOError:
                    break
                packet = b.accept(data, addr)
                if packet is not None:
                    pending[i] = (packet, addr)
        if len(pending) == len(bridges):
            started = True
            steps = {b.apply(pending[i][0]) for i, b in enumerate(bridges)}
            run.step(max(steps))
            for i, b in enumerate(bridges):
                b.answer(pending[i][1])
            pending.clear()
            if run.done:
                for b in bridges:
                    b.stats.ended = "the scenario's duration"
                return "done"
