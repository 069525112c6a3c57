"""The bridge: a run of bulletrov as ArduPilot SITL's JSON physics backend, in lockstep.

Each servo packet from SITL is one frame: its PWM values become the thrusters' commands
(:class:`~bulletrov.sitl.servos.ServoMap`), the simulation steps one frame period (the nearest whole
number of physics steps, at least one), and the reply carries the newest sample of the run, the one
taken at the start of the frame's last step, all of it at that sample's time: position and velocity
NED from home (the scenario's origin, at the sea surface), the attitude quaternion body FRD -> NED, the
IMU's specific force and rate from the scenario's IMU sensor (its mount, noise and bias; it measures
at every step), rangefinders from the altimeter and the DVL's altitude. The reply's timestamp is
bulletrov's clock after the frame (SITL's clock is bulletrov's; the state it reads is one physics
step old: a transport delay of one step, 1-2 ms, as between a real vehicle's sensors and its
autopilot, and a frame's servo outputs act on the state SITL sees from the next reply on). So the
first reply's timestamp is one step, never 0: SITL takes a timestamp of 0 as no time at all and its
clock of 0 as "not stopped" (``AP_HAL_SITL/system.cpp`` ``micros64``: the wall clock), and ArduSub
would boot on the wall clock (docs/ardusub.md, "Determinism"). Without packets nothing steps: SITL's
clock and bulletrov's stand still together. A packet with the frame count of the last one (SITL re-sends after a second
without a reply) is answered again without a step only when it reached the bridge's socket after the
reply went (the reply was lost): one that arrived before it crossed the reply, and SITL would take a
second copy for its next frame's reply, a frame's shift for the rest of the run. The kernel's arrival
time of the datagram decides (:func:`arrival_s`), not when the bridge reads it, which a loaded machine
or a stopped bridge delays by any amount. Anything else on
the port is counted and ignored. A script may hold the run at a simulated time
(:mod:`bulletrov.sitl.control`).

The frame's own cost is kept small (the issue's budget is 50 us): the commands are written in place
into the vehicle's live RPM array (:meth:`~bulletrov.inputs.InputSchedule.live_rpm`), the state and
the IMU's measurement are read as plain floats from what the run's observers hear (:class:`LastSample`),
and replies go out on a socket connected to SITL (:class:`ReplySocket`).
"""

from __future__ import annotations

import fcntl
import math
import socket
import struct
import time
from dataclasses import dataclass, field
from time import perf_counter
from typing import TYPE_CHECKING, Any


from bulletrov.errors import BulletrovError
from bulletrov.observer import Observer
from bulletrov.sitl.protocol import BY_SIZE, MAX_FRAME_RATE_HZ, Refused, ServoPacket, \
    parse_servo_packet, reply_format, steps_per_frame
from bulletrov.sitl.servos import ServoMap

if TYPE_CHECKING:
    from bulletrov.observer import Rows, VehicleView
    from bulletrov.sensors.base import Sensor
    from bulletrov.sitl.control import TimeControl
    from bulletrov.simulation import Simulation

#: the receive buffer [bytes]: SITL's packets are 40 or 72 bytes; a longer datagram is cut to this (and refused).
#: A small buffer is a cheaper receive (CPython allocates it, then shrinks it to the datagram)
MAX_DATAGRAM = 256
#: Linux's ioctl for the arrival time of a socket's last datagram (struct timeval, the real-time clock)
SIOCGSTAMP = 0x8906
#: a repeat that arrived this long [s] after the reply went is one SITL sent without it (the two clocks'
#: readings to compare them are microseconds apart; SITL re-sends a second after its frame)
LOST_MARGIN_S = 1e-3
STATE_COLUMNS = 13  #: a sample's first columns: north, east, down, q_w..q_z, u, v, w, p, q, r (bulletrov.sample)


class NoSitl(BulletrovError):
    """Nothing sent a servo packet within the first-packet timeout."""


@dataclass
class BridgeStats:
    """What the bridge saw and what it cost (``sitl`` in the run's summary)."""

    frames: int = 0  #: servo packets that stepped the simulation
    repeated: int = 0  #: packets with the last frame count (answered again, without a step, when the reply was lost)
    malformed: int = 0  #: SITL's magic, wrong length or frame rate
    foreign: int = 0  #: not SITL's at all
    restarts: int = 0  #: frame count went backwards (SITL restarted)
    frame_rate_hz: int | None = None  #: SITL's last frame rate
    steps_per_frame: int | None = None
    bridge_s: float = 0.0  #: wall time per frame outside the simulation's steps, summed [s]
    step_s: float = 0.0  #: wall time in the simulation's steps [s]
    holds: int = 0  #: times a script held the run (``--control``)
    held_s: float = 0.0  #: wall time the run was held [s] (in neither of the above)
    ended: str = ""  #: why the bridge stopped
    refusals: list[str] = field(default_factory=list)  #: the first few reasons, for the log

    def as_dict(self) -> dict[str, Any]:
        per = (lambda x: x / self.frames * 1e6 if self.frames else None)
        return {"frames": self.frames, "repeated": self.repeated, "malformed": self.malformed,
                "foreign": self.foreign, "restarts": self.restarts, "frame_rate_hz": self.frame_rate_hz,
                "steps_per_frame": self.steps_per_frame, "bridge_us_per_frame": per(self.bridge_s),
                "step_us_per_frame": per(self.step_s), "holds": self.holds, "held_s": self.held_s,
                "ended": self.ended, "refused": self.refusals}


class LastSample(Observer):
    """What the bridge answers with, kept from what the run's observers hear (read without asking the
    engine or the sensors again): the newest sample's 13-state as plain floats and its step, the IMU's
    newest CSV row (its measurement as plain floats), and whether a rangefinder has measured since the
    reply's text for them was made."""

    def __init__(self, imu: "Sensor", rangefinders: "tuple[Sensor, ...]") -> None:
        self.k = -1  #: the sample's step (-1: none yet)
        self.state: list[float] = []  #: its state, world NED / body FRD (bulletrov.state's 13 numbers)
        self.imu = imu
        self.imu_row: list[float] | None = None  #: the IMU's newest row (Sensor.sample's: t, outputs, ...)
        self.rangefinders = rangefinders
        self.ranges_new = True  #: a rangefinder has measured anew (the reply's format is to be made again)

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        data = rows.data
        self.k = rows.k0 + data.shape[0] - 1
        self.state = data[-1, :STATE_COLUMNS].tolist()

    def on_sensor(self, sim: "VehicleView", sensor: "Sensor", row: list[float]) -> None:
        if sensor is self.imu:
            self.imu_row = row
        elif sensor in self.rangefinders:
            self.ranges_new = True


def open_socket(port: int, host: str = "127.0.0.1") -> socket.socket:
    """The UDP socket SITL sends to (bound to loopback), its datagrams stamped with their arrival time
    by the kernel (:func:`arrival_s`)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, port))
    arrival_s(sock)  # (the first ask turns the stamps on: no datagram yet)
    return sock


def arrival_s(sock: socket.socket) -> float | None:
    """When the last datagram read from ``sock`` reached it (the kernel's stamp, ``time.time()``'s clock)
    [s]; None before the first, or where the system has no SIOCGSTAMP. The stamps cost the kernel a clock
    read per datagram; asked only for a repeated frame."""
    try:
        sec, usec = struct.unpack("@ll", fcntl.ioctl(sock.fileno(), SIOCGSTAMP, bytes(16)))
    except OSError:
        return None
    return sec + usec * 1e-6


class ReplySocket:
    """Where the replies go: a UDP socket connected to the SITL that sent the frame, connected anew when
    another does (a restarted SITL sends from a new port). A connected socket keeps its route: a reply
    costs the kernel about 3 us less than ``sendto`` on the receiving socket, which looks the route up
    for every datagram. SITL reads its replies from any address (``SIM_JSON.cpp``: ``recv`` on a socket
    it does not connect), so they may come from this socket's own port."""

    def __init__(self) -> None:
        self.sock: socket.socket | None = None
        self.peer: Any = None  #: the address it is connected to

    def send(self, data: bytes, addr: Any) -> None:
        """``data`` to ``addr`` (SITL's address, as ``recvfrom`` gave it). A SITL that has gone loses its
        reply, as with ``sendto``: a connected socket hears of it (ICMP port unreachable) and reports it
        on its next send instead of sending; that send is made again."""
        if addr != self.peer:
            if self.sock is None:
                self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sock.connect(addr)
            self.peer = addr
        try:
            self.sock.send(data)  # type: ignore[union-attr]
        except ConnectionRefusedError:  # (an earlier reply's; this one was not sent)
            try:
                self.sock.send(data)  # type: ignore[union-attr]
            except ConnectionRefusedError:
                pass

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock, self.peer = None, None


def set_receive_timeout(sock: socket.socket, timeout_s: float) -> None:
    """A blocking socket whose receive gives up after ``timeout_s`` [s] (BlockingIOError), timed by the
    kernel (SO_RCVTIMEO). CPython's own socket timeout polls before every receive and every send: two
    system calls more per frame, a fifth of the bridge's cost."""
    sock.settimeout(None)
    whole = int(timeout_s)
    micro = min(int(round((timeout_s - whole) * 1e6)), 999_999)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, struct.pack("@ll", whole, micro))


class Bridge:
    """One vehicle answering one SITL instance on ``sock`` (see the module docstring). Made before the
    run's first step: it attaches an observer of the vehicle's samples (:class:`LastSample`).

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
        The vehicle (``inputs``, ``attach``, ``k``); None: ``run`` itself (one vehicle). Its RPM is the
        bridge's from the vehicle's current step on (:meth:`~bulletrov.inputs.InputSchedule.live_rpm`).
    control
        A script's hold on simulated time (:mod:`bulletrov.sitl.control`); None: SITL alone sets the pace.
    """

    def __init__(self, run: Any, sock: socket.socket, servo_map: ServoMap, imu: "Sensor",
                 rangefinders: list[tuple["Sensor", str]], vehicle: Any = None,
                 control: "TimeControl | None" = None) -> None:
        self.sim = run
        self.vehicle = vehicle if vehicle is not None else run
        self.sock = sock
        self.map = servo_map
        self.imu = imu
        self.rangefinders = rangefinders
        self.stats = BridgeStats()
        self._last_count: int | None = None
        self._reply: bytes | None = None
        self._sent_at = 0.0  #: when the last reply went (perf_counter) [s]
        self._pwm: tuple[int, ...] | None = None
        self._commands: list[float] | None = None
        # the thrusters' commands, written in place before each frame's steps (no schedule entry a frame)
        self._rpm = self.vehicle.inputs.live_rpm(self.vehicle.k)
        if self._rpm.shape != (servo_map.n_thrusters,):
            raise ValueError(f"the servo map drives {servo_map.n_thrusters} thrusters, the vehicle has {self._rpm.size}")
        self._write_rpm = struct.Struct(f"={servo_map.n_thrusters}d").pack_into
        self._sample = self.vehicle.attach(LastSample(imu, tuple(s for s, _ in rangefinders)))
        self.control = control
        self._dt = float(run.dt)
        self._format = reply_format()  #: the reply's format with the rangefinders' newest text
        self.replies = ReplySocket()
        # where the IMU's row (its CSV columns: Sensor.header) has its angular rate and specific force
        header = imu.header()
        self._gyro_at, self._accel_at = header.index("angular_rate_1"), header.index("specific_force_1")

    def close(self) -> None:
        """Close the reply socket (the receiving one is the caller's)."""
        self.replies.close()

    @property
    def started(self) -> bool:
        """A servo packet has stepped the simulation."""
        return self.stats.frames > 0

    def serve(self, first_timeout_s: float, idle_timeout_s: float) -> str:
        """Answer packets until SITL stops sending for ``idle_timeout_s`` after the first frame
        (returns ``"ended"``) or the scenario's duration is reached (``"done"``). :class:`NoSitl` when
        nothing arrives within ``first_timeout_s``."""
        sock, sim, handle, recvfrom = self.sock, self.sim, self.handle, self.sock.recvfrom
        set_receive_timeout(sock, first_timeout_s)
        while True:
            try:
                data, addr = recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, socket.timeout):
                if not self.started:
                    raise NoSitl(f"no servo packet from ArduSub SITL within {first_timeout_s:g} s") from None
                self.stats.ended = f"no packet for {idle_timeout_s:g} s"
                return "ended"
            if handle(data, addr):
                if self.stats.frames == 1:
                    set_receive_timeout(sock, idle_timeout_s)
                if sim.done:
                    self.stats.ended = "the scenario's duration"
                    return "done"

    def handle(self, data: bytes, addr: Any) -> bool:
        """One datagram: a new frame steps and is answered (True); a repeat is answered again if the
        reply was lost (:meth:`reply_lost`); anything else is counted (False for both)."""
        t0 = perf_counter()
        fields = self.accept(data, addr)
        if fields is None:
            return False
        n = self.apply(fields)
        t1 = perf_counter()
        self.sim.step(n)
        t2 = perf_counter()
        held = self.answer(addr)
        stats = self.stats
        stats.step_s += t2 - t1
        stats.bridge_s += (t1 - t0) + (self._sent_at - t2) - held
        return True

    def accept(self, data: bytes, addr: Any) -> tuple[int, ...] | None:
        """The datagram's fields (magic, frame rate, frame count, pwm...) when it is a new frame; None for
        a repeat (answered again at once if the reply was lost) or a refused one (counted)."""
        layout = BY_SIZE.get(len(data))
        if layout is not None:
            fields = layout[1](data)
            if fields[0] == layout[0] and 0 < fields[1] <= MAX_FRAME_RATE_HZ:
                count, last = fields[2], self._last_count
                if count == last and self._reply is not None:
                    self.stats.repeated += 1
                    if self.reply_lost():
                        self.replies.send(self._reply, addr)
                        self._sent_at = perf_counter()
                    return None
                if last is not None and count < last:
                    self.stats.restarts += 1
                self._last_count = count
                return fields
        self._refuse(parse_servo_packet(data) if len(data) < MAX_DATAGRAM else
                     Refused("foreign", f"a datagram of {MAX_DATAGRAM} bytes or more"))
        return None

    def reply_lost(self) -> bool:
        """The repeated frame just read reached the socket after the last reply went (by more than
        :data:`LOST_MARGIN_S`): SITL sent it without having the reply. One that arrived before crossed
        the reply (SITL re-sends after a second without one, and has the reply by now)."""
        came = arrival_s(self.sock)
        if came is None:  # (no stamps: never a second copy; a lost reply is then not made good)
            return False
        sent = self._sent_at + (time.time() - perf_counter())  # (the reply's time on the stamps' clock)
        return came > sent + LOST_MARGIN_S

    def _refuse(self, refused: ServoPacket | Refused) -> None:
        stats = self.stats
        assert isinstance(refused, Refused)
        if refused.kind == "malformed":
            stats.malformed += 1
        else:
            stats.foreign += 1
        if len(stats.refusals) < 5:
            stats.refusals.append(f"{refused.kind}: {refused.reason}")

    def apply(self, fields: tuple[int, ...]) -> int:
        """The frame's thruster commands set (from :meth:`accept`'s fields); returns its physics steps."""
        stats = self.stats
        if fields[1] != stats.frame_rate_hz:
            stats.frame_rate_hz = fields[1]
            stats.steps_per_frame = steps_per_frame(fields[1], self.sim.dt)
        pwm = fields[3:]
        if pwm != self._pwm:  # (servos often hold still: disarmed, or steady)
            self._pwm = pwm
            commands = self.map.command_list(pwm)
            if commands != self._commands:  # (the PWM moved inside the ESC's dead band: nothing to do)
                self._commands = commands
                # into the live RPM array (the map's commands are finite, one per thruster): struct writes
                # the 8-byte floats where NumPy would build a new array
                self._write_rpm(self._rpm, 0, *commands)
        return stats.steps_per_frame  # type: ignore[return-value]

    def answer(self, addr: Any) -> float:
        """After the frame's steps: the reply to SITL (held first while a script holds the run).
        Returns the wall time held [s]."""
        self._reply = self.reply()
        held = 0.0 if self.control is None else self.hold([self])
        self.replies.send(self._reply, addr)
        self._sent_at = perf_counter()
        self.stats.frames += 1
        return held

    def hold(self, bridges: "list[Bridge]") -> float:
        """Before the replies of ``bridges`` (this one among them) go: held while the script says so
        (:meth:`TimeControl.hold`). Returns the wall time held [s]."""
        t = (self._sample.k + 1) * self._dt  # (the reply's timestamp)
        control = self.control
        if control is None or not control.due(t):
            return 0.0
        t0 = perf_counter()

        def repeated(i: int) -> None:
            bridges[i].stats.repeated += 1

        control.hold(t, self.stats.frames + 1, [b.sock for b in bridges], repeated)
        held = perf_counter() - t0
        for b in bridges:
            b.stats.holds += 1
            b.stats.held_s += held
        return held

    def reply(self) -> bytes:
        """The newest sample as SITL reads it (see the module docstring; plain floats: a 3-vector a
        frame costs less so than through NumPy)."""
        sample = self._sample
        row = sample.imu_row
        if row is None or sample.k < 0:
            raise BulletrovError("the IMU has not measured yet")
        i, j = self._gyro_at, self._accel_at
        gx, gy, gz, ax, ay, az = row[i], row[i + 1], row[i + 2], row[j], row[j + 1], row[j + 2]
        check = gx + gy + gz + ax + ay + az
        if check - check != 0.0:  # (nan or inf: SITL's parser would read garbage; the state is finite,
            # the run ends at a divergence, and the rangefinders' text is checked where it is made)
            raise ValueError(f"a SITL reply carries finite numbers only, got the IMU's {row[1:]}")
        n, e, d, w, qx, qy, qz, u, v, r = sample.state[:10]
        # the body velocity to NED: v' = v + w t + q_vec x t, t = 2 (q_vec x v)
        tx, ty, tz = 2.0 * (qy * r - qz * v), 2.0 * (qz * u - qx * r), 2.0 * (qx * v - qy * u)
        if sample.ranges_new:
            sample.ranges_new = False
            self._format = self._ranges_format()
        return self._format % ((sample.k + 1) * self._dt, gx, gy, gz, ax, ay, az, n, e, d,
                               u + w * tx + (qy * tz - qz * ty), v + w * ty + (qz * tx - qx * tz),
                               r + w * tz + (qx * ty - qy * tx), w, qx, qy, qz)

    def _ranges_format(self) -> bytes:
        """The reply's format with rng_1, rng_2, ... written in: each rangefinder's newest distance (no
        echo: left out). Made again only when one has measured anew (they measure at 5-10 Hz, the frames
        come at 1 kHz)."""
        ranges: list[float | None] = []
        for sensor, output in self.rangefinders:
            m = sensor.last_delivered
            d = float(m[1][output][0]) if m is not None and m[2] else math.nan
            ranges.append(d if math.isfinite(d) else None)
        return reply_format(ranges)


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
    pending: dict[int, tuple[tuple[int, ...], Any]] = {}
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
            for b in bridges:
                b._reply = b.reply()
            bridges[0].hold(bridges)
            for i, b in enumerate(bridges):
                b.replies.send(b._reply, pending[i][1])  # type: ignore[arg-type]
                b._sent_at = perf_counter()
                b.stats.frames += 1
            pending.clear()
            if run.done:
                for b in bridges:
                    b.stats.ended = "the scenario's duration"
                return "done"
