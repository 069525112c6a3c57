"""ArduSub SITL (the real firmware, ../shared/ardusub/ardusub) flies the simulated BlueROV2 Heavy through
``bulletrov sitl bluerov2_ardusub --ardusub``, with pymavlink as the ground station and a script keyed to
simulated time (``--control``: the bridge holds the run every 0.1 s of simulated time while the script
sends its MAVLink messages; ArduSub's file log off, ``LOG_BACKEND_TYPE 0``: its logger's thread runs on the
wall clock and the main loop waits on it at arming). One full flight for the module (the firmware boots
once): a submarine's HEARTBEAT, MANUAL and arming, forward on the pilot's input moves the vehicle north
while it heads north, a yaw input turns it the way ArduSub's heading reports, stopping the bridge (SIGSTOP)
for 3 s freezes ArduSub's clock with bulletrov's, ALT_HOLD after a dive to 5 m holds the depth within 0.2 m
for 30 s, ArduSub's depth equals bulletrov's, the motor test of each servo spins the thruster ArduSub's
motor matrix says. A second run of the same script's first part (boot, arming, forward, yaw and the
SIGSTOP) gives the same timeseries, byte for byte, every row. Skipped with a reason where the binary (GPL:
never copied into the project) or pymavlink is absent."""

from __future__ import annotations

import fcntl
import json
import math
import os
import signal
import socket
import subprocess
import sys
import termios
import time
from pathlib import Path

import numpy as np
import pytest

mavutil = pytest.importorskip("pymavlink.mavutil", reason="pymavlink (the test extra) is not installed")

ROOT = Path(__file__).resolve().parents[1]


def _find_ardusub() -> Path | None:
    """../shared/ardusub/ardusub from the repository root (a worktree's too), or $BULLETROV_ARDUSUB."""
    env = os.environ.get("BULLETROV_ARDUSUB")
    candidates = [Path(env)] if env else []
    candidates += [p / "shared" / "ardusub" / "ardusub" for p in (ROOT.parent, *ROOT.parents)]
    return next((c for c in candidates if c.is_file() and os.access(c, os.X_OK)), None)


ARDUSUB = _find_ardusub()
pytestmark = pytest.mark.skipif(ARDUSUB is None, reason="no ArduSub SITL binary at ../shared/ardusub/ardusub "
                                                        "(or $BULLETROV_ARDUSUB)")
M = mavutil.mavlink


def _free_instance(first: int) -> int:
    """The first SITL instance from ``first`` on whose ports are free here (physics UDP 9002 + 10 N,
    MAVLink TCP 5760 + 10 N .. + 2): another run of this test (a second worktree's suite) may hold one."""
    for n in range(first, first + 500):
        try:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as u:
                u.bind(("127.0.0.1", 9002 + 10 * n))
                for port in range(5760 + 10 * n, 5763 + 10 * n):
                    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as t:
                        t.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                        t.bind(("0.0.0.0", port))
            return n
        except OSError:
            continue
    raise RuntimeError(f"no free SITL instance from {first} on")


#: clear of a SITL a user may run on instance 0 (ports 9032 and 5790 and up)
INSTANCE = _free_instance(3 + os.getpid() % 100)
WAIT = 600.0  #: generous bound on any wait (the machine may be loaded)
TICK = 0.1  #: the script acts every 0.1 s of simulated time
#: ArduSub's vectored_6dof motor factors (AP_Motors6DOF::setup_motors): roll, pitch, yaw, throttle,
#: forward, lateral; and each one's body wrench axis (tau_K, tau_M, tau_N, -tau_Z, tau_X, tau_Y)
FACTORS = [(0, 0, 1, 0, -1, 1), (0, 0, -1, 0, -1, -1), (0, 0, -1, 0, 1, 1), (0, 0, 1, 0, 1, -1),
           (1, -1, 0, -1, 0, 0), (-1, -1, 0, -1, 0, 0), (1, 1, 0, -1, 0, 0), (-1, 1, 0, -1, 0, 0)]
AXES = [("tau_K", 1), ("tau_M", 1), ("tau_N", 1), ("tau_Z", -1), ("tau_X", 1), ("tau_Y", 1)]

# -- the script: (until [s] of simulated time, what the pilot sends every tick before it) -------------
BOOT_S = 10.0  #: ArduSub's EKF settles (it arms from about 5 s)
FORWARD = (BOOT_S + 2.5, BOOT_S + 6.5)  #: 60 % forward stick, in STABILIZE
YAW = (BOOT_S + 9.0, BOOT_S + 12.0)  #: 40 % yaw stick
STOP_AT = BOOT_S + 13.0  #: the bridge is stopped (SIGSTOP) for 3 s of wall time in the second after
FIRST_PART_S = STOP_AT + 2.0  #: what the second run repeats
DIVE = (FIRST_PART_S, FIRST_PART_S + 12.0)  #: ALT_HOLD, throttle stick down
HOLD = (DIVE[1], DIVE[1] + 34.0)  #: ALT_HOLD, no input
MOTOR_TEST_S = 1.3  #: each motor 1 s at 1700 us, then 0.3 s at 1500 us


class Clock:
    """The bridge's --control port: simulated time goes on only as far as the script says."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.settimeout(WAIT)
        self.addr = ("127.0.0.1", port)
        self.t = 0.0

    def until(self, t: float) -> float:
        """Run to the first reply at ``t`` [s] or later; returns its time."""
        self.sock.sendto(b"until %r" % t, self.addr)
        words = self.sock.recv(256).split()
        assert words[0] == b"held", words
        self.t = float(words[1])
        return self.t

    def free(self) -> None:
        self.sock.sendto(b"until inf", self.addr)


class Station:
    """A ground station: pymavlink on SITL's TCP port; what ArduSub sends is read (and kept) while the
    run is held, what the script sends is in ArduSub's socket before the run goes on."""

    def __init__(self, port: int) -> None:
        self.m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", retries=600, source_system=255)
        self.m.target_system, self.m.target_component = 1, 1
        self.last: dict[str, object] = {}
        self.texts: list[str] = []
        self.log: list[tuple[float, object]] = []  #: (ArduSub's time [s], message) of every one read
        self.t_boot = 0.0  #: ArduSub's clock [s] (time_boot_ms of its newest message)

    def read(self) -> None:
        while (msg := self.m.recv_match(blocking=False)) is not None:
            kind = msg.get_type()
            if kind == "BAD_DATA":
                continue
            self.last[kind] = msg
            if kind == "STATUSTEXT":
                self.texts.append(msg.text)
            if hasattr(msg, "time_boot_ms"):
                self.t_boot = msg.time_boot_ms / 1000.0
            self.log.append((self.t_boot, msg))

    def delivered(self) -> None:
        """Until ArduSub's kernel has acknowledged every byte sent (TIOCOUTQ: none unacknowledged)."""
        deadline = time.monotonic() + WAIT
        buf = bytearray(4)
        while time.monotonic() < deadline:
            fcntl.ioctl(self.m.port.fileno(), termios.TIOCOUTQ, buf)
            if int.from_bytes(buf, sys.byteorder) == 0:
                return
            time.sleep(0.0005)
        raise AssertionError("ArduSub did not take the script's messages")

    def sticks(self, x: int = 0, y: int = 0, z: int = 500, r: int = 0) -> None:
        self.m.mav.manual_control_send(1, x, y, z, r, 0)

    def mode(self, number: int) -> None:
        self.m.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)

    def arm(self) -> None:
        self.m.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)

    def motor_test(self, motor: int, pwm: int) -> None:
        self.m.mav.command_long_send(1, 1, M.MAV_CMD_DO_MOTOR_TEST, 0, motor, M.MOTOR_TEST_THROTTLE_PWM, pwm, 0, 1,
                                     M.MOTOR_TEST_ORDER_BOARD, 0)

    def armed(self) -> bool:
        hb = self.last.get("HEARTBEAT")
        return bool(hb is not None and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)  # type: ignore[attr-defined]


def _tick(t: float) -> int:
    return round(t / TICK)


def fly(gs: Station, clock: Clock, bridge: subprocess.Popen, end_s: float) -> dict[str, object]:
    """The script up to ``end_s`` of simulated time, tick by tick: the pilot's input (and the commands
    of that tick) go to ArduSub while the run is held, then the run goes on to the next tick. Returns
    what the test reads afterwards (what ArduSub said, and when)."""
    seen: dict[str, object] = {}
    clock.until(0.0)
    n = 0
    while n < _tick(end_s):
        t = n * TICK
        if n < _tick(BOOT_S):
            if n == _tick(1.0):
                gs.m.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_ALL, 10, 1)
            gs.sticks()
        elif n < _tick(FORWARD[0]):
            if n == _tick(BOOT_S):
                gs.mode(19)  # MANUAL
            elif n == _tick(BOOT_S + 1.0):
                seen["manual"] = gs.last["HEARTBEAT"].custom_mode  # type: ignore[attr-defined]
                gs.arm()
            elif n == _tick(BOOT_S + 2.0):
                seen["armed"] = gs.armed()
                # the pilot flies in STABILIZE (ArduSub levels the vehicle): in MANUAL, 60 % forward
                # thrust 8.5 cm below the CG pitches this Heavy (its CB 1 cm above the CG) over
                gs.mode(0)
            gs.sticks()
        elif n < _tick(FORWARD[1]):
            gs.sticks(x=600)
        elif n < _tick(YAW[0]):
            if n == _tick(YAW[0]) - 1:
                seen["yaw0"] = (clock.t, gs.last["ATTITUDE"].yaw)  # type: ignore[attr-defined]
            gs.sticks()
        elif n < _tick(YAW[1]):
            gs.sticks(r=400)
        elif n < _tick(STOP_AT):
            gs.sticks()
        elif n == _tick(STOP_AT):
            seen["yaw1"] = (clock.t, gs.last["ATTITUDE"].yaw)  # type: ignore[attr-defined]
            gs.sticks()
            gs.delivered()
            # lockstep: the run let go for a second, the bridge stopped at once for 3 s of wall time
            before = gs.t_boot
            n += _tick(1.0)
            clock.sock.sendto(b"until %r" % (n * TICK - 1e-4), clock.addr)
            os.kill(bridge.pid, signal.SIGSTOP)
            try:
                time.sleep(3.0)
                gs.read()
                seen["sigstop"] = (before, gs.t_boot)
            finally:
                os.kill(bridge.pid, signal.SIGCONT)
            words = clock.sock.recv(256).split()
            assert words[0] == b"held", words
            clock.t = float(words[1])
            gs.read()
            continue
        elif n < _tick(DIVE[0]):
            gs.sticks()
        elif n < _tick(DIVE[1]):
            if n == _tick(DIVE[0]):
                gs.mode(2)  # ALT_HOLD (depth hold)
            gs.sticks(z=150)
        elif n < _tick(HOLD[1]):
            gs.sticks()
        else:  # motor tests: motor by motor (0-based, board order), with the pilot's input going on
            motor, into = divmod(n - _tick(HOLD[1]), _tick(MOTOR_TEST_S))
            if motor < 8:
                gs.motor_test(motor, 1700 if into < _tick(1.0) else 1500)
            gs.sticks()  # (ArduSub's pilot-input failsafe disarms after 3 s without)
        gs.delivered()
        n += 1
        clock.until(n * TICK - 1e-4)  # (the reply nearest the tick: its time is a whole number of steps)
        gs.read()
    seen["texts"] = list(gs.texts)
    seen["log"] = gs.log
    return seen


def _session(out: Path, end_s: float) -> tuple[dict[str, object], dict[str, np.ndarray], dict, bytes]:
    """One run of the bridge with ArduSub and the script to ``end_s``: (what the script saw, the
    timeseries as {column: array}, the summary, the timeseries file's bytes)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    # ArduSub's file logger works on a thread paced by the wall clock, and the main loop waits on it (docs/
    # ardusub.md, "Repeatable scripts"): off, for a run that is a function of the replies and the script alone
    (out.parent / "repeatable.parm").write_text("LOG_BACKEND_TYPE 0\n")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        control = s.getsockname()[1]
    cmd = [sys.executable, "-m", "bulletrov", "sitl", "bluerov2_ardusub", "--ardusub", str(ARDUSUB),
           "--instance", str(INSTANCE), "--speedup", "100", "--idle", "5", "--no-plots", "--out", str(out),
           "--control", str(control), "--params", str(out.parent / "repeatable.parm"),
           "--set", "simulation.dt=0.002",  # 500 Hz frames (ArduSub's loop runs at 400 Hz)
           "--set", "sensors=[{type: imu, rate: 500}, {type: depth, rate: 10}, {type: altimeter, rate: 10}]"]
    bridge = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=out.parent)
    try:
        assert bridge.stdout is not None
        while "send 'until T'" not in (line := bridge.stdout.readline()):
            assert line, bridge.stderr.read() if bridge.stderr else ""
        gs = Station(5760 + 10 * INSTANCE)
        seen = fly(gs, Clock(control), bridge, end_s)
        seen["heartbeat_type"] = gs.last["HEARTBEAT"].type  # type: ignore[attr-defined]
        Clock(control).free()
        gs.m.close()
    finally:
        if bridge.poll() is None:
            os.kill(bridge.pid, signal.SIGCONT)
            bridge.send_signal(signal.SIGTERM)
        stdout, stderr = bridge.communicate(timeout=WAIT)
    assert bridge.returncode in (0, 143), stderr
    raw = (out / "timeseries.csv").read_bytes()
    with open(out / "timeseries.csv") as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    series = {n: data[:, i] for i, n in enumerate(names)}
    summary = json.loads((out / "summary.json").read_text())
    return seen, series, summary, raw


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """The whole script: (what ArduSub reported, bulletrov's timeseries, summary, timeseries bytes)."""
    return _session(tmp_path_factory.mktemp("sitl") / "run", HOLD[1] + 8 * MOTOR_TEST_S + 0.5)


def _window(series, t0: float, t1: float) -> np.ndarray:
    return (series["t"] >= t0) & (series["t"] <= t1)


def test_ardusub_is_a_submarine_in_manual_and_armed(flight):
    seen, _, summary, _ = flight
    assert seen["heartbeat_type"] == M.MAV_TYPE_SUBMARINE
    assert seen["manual"] == 19 and seen["armed"], seen["texts"]
    assert summary["sitl"]["frames"] > 0 and summary["sitl"]["malformed"] == 0


def test_forward_on_the_sticks_moves_the_vehicle_north_heading_north(flight):
    _, s, _, _ = flight
    w = _window(s, FORWARD[0], FORWARD[1] + 1.0)
    north, east = s["north"][w], s["east"][w]
    assert abs(s["yaw"][w][0]) < math.radians(10)  # heading north at the start
    assert north[-1] - north[0] > 0.3  # moved north...
    assert abs(east[-1] - east[0]) < 0.3 * (north[-1] - north[0])  # ...not east


def test_a_yaw_input_turns_the_vehicle_the_way_ardusub_reports(flight):
    seen, s, _, _ = flight
    (t0, yaw0), (t1, yaw1) = seen["yaw0"], seen["yaw1"]
    w = _window(s, t0, t1)
    ours = math.remainder(s["yaw"][w][-1] - s["yaw"][w][0], 2 * math.pi)
    theirs = math.remainder(yaw1 - yaw0, 2 * math.pi)
    assert abs(ours) > math.radians(20)
    assert np.sign(ours) == np.sign(theirs) and abs(ours - theirs) < math.radians(10)


def test_alt_hold_after_a_dive_to_5_m_holds_depth_within_0_2_m_for_30_s(flight):
    _, s, _, _ = flight
    t = HOLD[0] + 3.0  # the dive's momentum absorbed
    w = _window(s, t, t + 30.0)
    down = s["down"][w]
    assert down[0] > 4.8
    assert np.abs(down - down[0]).max() <= 0.2


def test_ardusubs_depth_equals_bulletrovs_within_5_cm(flight):
    """VFR_HUD.alt (ArduSub's depth, from its barometer: water pressure; negative down) at the time of
    ArduSub's message before it, against bulletrov's depth then, while it holds depth."""
    seen, s, _, _ = flight
    hold = np.array([(t, -m.alt) for t, m in seen["log"]  # type: ignore[attr-defined]
                     if m.get_type() == "VFR_HUD" and HOLD[0] + 3.0 <= t <= HOLD[1]])
    assert len(hold) > 100
    ours = np.interp(hold[:, 0], s["t"], s["down"])
    assert np.abs(hold[:, 1] - ours).max() < 0.05


def test_each_motor_test_spins_the_thruster_ardusubs_matrix_says_the_way_it_says(flight):
    _, s, _, _ = flight
    for motor in range(8):
        t0 = HOLD[1] + motor * MOTOR_TEST_S
        w = _window(s, t0 + 0.3, t0 + 1.0)
        spinning = [i for i in range(8) if np.abs(s[f"rpm_{i + 1}"][w]).max() > 100.0]
        assert spinning == [motor], (motor, spinning)
        for f, (axis, sign) in zip(FACTORS[motor], AXES):
            if f:
                assert np.sign(np.median(s[axis][w])) == np.sign(f * sign), (motor, axis)


def test_sigstop_of_the_bridge_freezes_ardusubs_clock(flight):
    seen, s, summary, _ = flight
    before, after = seen["sigstop"]
    assert after - before < 0.5  # 3 s of wall time went by, ArduSub's clock did not advance
    # bulletrov's clock is the frames: every step came with a frame (SIGTERM may end the run between a
    # frame's step and its count)
    assert 0 <= summary["steps"] - summary["sitl"]["frames"] * summary["sitl"]["steps_per_frame"] <= 1


def test_two_runs_of_the_same_script_give_the_same_timeseries(flight, tmp_path):
    """The script's first part again, in a new session (ArduSub booted anew): byte for byte the same
    timeseries (every column: state, forces, thruster commands, IMU noise included) through ArduSub's
    boot, MANUAL, arming, STABILIZE, the forward and yaw inputs and the SIGSTOP, every row up to the
    script's last hold. (With a first reply at timestamp 0 ArduSub booted on the wall clock, SITL's clock
    of 0 being "not stopped", and the runs parted by centimetres: docs/ardusub.md, "Determinism".)"""
    *_, first = flight
    *_, again = _session(tmp_path / "again", FIRST_PART_S)
    a, b = first.splitlines(), again.splitlines()
    assert a[0] == b[0]
    held = [r for r in b[1:] if float(r.split(b",")[0]) <= FIRST_PART_S - TICK]
    assert len(held) > 45 * (FIRST_PART_S - TICK)  # (50 rows a second: the whole part, every row)
    assert a[1:1 + len(held)] == held
    names = a[0].decode().split(",")
    moved = np.array([[float(x) for x in r.split(b",")] for r in held])
    n, e, yaw = (names.index(k) for k in ("north", "east", "yaw"))
    # (not a run standing still: the pilot's inputs moved it and turned it)
    assert np.hypot(moved[:, n] - moved[0, n], moved[:, e] - moved[0, e]).max() > 1.0
    assert np.abs(np.angle(np.exp(1j * (moved[:, yaw] - moved[0, yaw])))).max() > math.radians(20.0)
