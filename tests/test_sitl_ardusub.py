"""ArduSub SITL (the real firmware, ../shared/ardusub/ardusub) flies the simulated BlueROV2 Heavy
through ``bulletrov sitl bluerov2_ardusub --ardusub``, with pymavlink as the ground station. One session
for the module (the firmware boots once): a submarine's HEARTBEAT, MANUAL and arming, forward on the
pilot's input moves the vehicle north while it heads north, a yaw input turns it the way ArduSub's
heading reports, ALT_HOLD after a dive to 5 m holds the depth within 0.2 m for 30 s, ArduSub's depth
equals bulletrov's, the motor test of each servo spins the thruster ArduSub's motor matrix says, and
stopping the bridge (SIGSTOP) for 3 s freezes ArduSub's clock with bulletrov's. Skipped with a reason
where the binary (GPL: never copied into the project) or pymavlink is absent."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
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
INSTANCE = 3  #: ports 9032 (physics) and 5790 (MAVLink): clear of a SITL a user may run on instance 0
WAIT = 600.0  #: generous bound on any wait (the machine may be loaded)
#: ArduSub's vectored_6dof motor factors (AP_Motors6DOF::setup_motors): roll, pitch, yaw, throttle,
#: forward, lateral; and each one's body wrench axis (tau_K, tau_M, tau_N, -tau_Z, tau_X, tau_Y)
FACTORS = [(0, 0, 1, 0, -1, 1), (0, 0, -1, 0, -1, -1), (0, 0, -1, 0, 1, 1), (0, 0, 1, 0, 1, -1),
           (1, -1, 0, -1, 0, 0), (-1, -1, 0, -1, 0, 0), (1, 1, 0, -1, 0, 0), (-1, 1, 0, -1, 0, 0)]
AXES = [("tau_K", 1), ("tau_M", 1), ("tau_N", 1), ("tau_Z", -1), ("tau_X", 1), ("tau_Y", 1)]


class Station:
    """A ground station: pymavlink on SITL's TCP port, the newest message of each type kept."""

    def __init__(self, port: int) -> None:
        self.m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", retries=600, source_system=255)
        self.last: dict[str, object] = {}
        self.texts: list[str] = []
        self.heartbeat = self.m.wait_heartbeat(timeout=WAIT)
        self.m.mav.request_data_stream_send(self.m.target_system, self.m.target_component,
                                            M.MAV_DATA_STREAM_ALL, 10, 1)

    @property
    def t_boot(self) -> float:
        """ArduSub's clock [s] (time_boot_ms of its newest message)."""
        return self.last.get("_t", 0.0)  # type: ignore[return-value]

    def sticks(self, x: int = 0, y: int = 0, z: int = 500, r: int = 0) -> None:
        self.m.mav.manual_control_send(self.m.target_system, x, y, z, r, 0)

    def pump(self, seconds: float | None = None, until=None, send=None, record=None) -> None:
        """Read messages until ArduSub's clock has advanced ``seconds`` or ``until()`` holds, sending
        ``send()`` at about 20 Hz of wall time (the pilot's sticks) and calling ``record(msg)``."""
        end, last_send, sent_at, deadline = None, 0.0, -1.0, time.monotonic() + WAIT
        while time.monotonic() < deadline:
            # 20 Hz of wall time, and at least 10 Hz of ArduSub's time however fast it runs (its motor
            # test and pilot-input watchdogs count its own milliseconds)
            if send is not None and (time.monotonic() - last_send > 0.05 or self.t_boot - sent_at >= 0.1):
                send()
                last_send, sent_at = time.monotonic(), self.t_boot
            msg = self.m.recv_match(blocking=True, timeout=0.05)
            if msg is None:
                continue
            kind = msg.get_type()
            self.last[kind] = msg
            if kind == "STATUSTEXT":
                self.texts.append(msg.text)
            if hasattr(msg, "time_boot_ms"):
                self.last["_t"] = msg.time_boot_ms / 1000.0
                if seconds is not None:
                    end = self.t_boot + seconds if end is None else end
                    if self.t_boot >= end:
                        return
            if record is not None:
                record(msg)
            if until is not None and until():
                return
        raise AssertionError(f"ArduSub did not get there within {WAIT:g} s; its messages: {self.texts[-10:]}")

    def mode(self, number: int) -> None:
        self.m.mav.set_mode_send(self.m.target_system, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)
        self.pump(until=lambda: self.last["HEARTBEAT"].custom_mode == number, send=self.sticks)  # type: ignore[attr-defined]

    def armed(self) -> bool:
        hb = self.last.get("HEARTBEAT")
        return bool(hb is not None and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)  # type: ignore[attr-defined]

    def arm(self) -> None:
        self.m.arducopter_arm()
        self.pump(until=self.armed, send=self.sticks)


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """One flight: (what ArduSub reported, bulletrov's timeseries as {column: array}, summary)."""
    out = tmp_path_factory.mktemp("sitl") / "run"
    cmd = [sys.executable, "-m", "bulletrov", "sitl", "bluerov2_ardusub", "--ardusub", str(ARDUSUB),
           "--instance", str(INSTANCE), "--speedup", "20", "--idle", "5", "--no-plots", "--out", str(out),
           "--set", "simulation.dt=0.002",  # 500 Hz frames (ArduSub's loop runs at 400 Hz)
           "--set", "sensors=[{type: imu, rate: 500}, {type: depth, rate: 10}, {type: altimeter, rate: 10}]"]
    bridge = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=out.parent)
    seen: dict[str, object] = {}
    try:
        gs = Station(5760 + 10 * INSTANCE)
        seen["heartbeat_type"] = gs.heartbeat.type
        gs.pump(until=lambda: "GLOBAL_POSITION_INT" in gs.last and gs.t_boot > 5.0, send=gs.sticks)
        gs.mode(19)  # MANUAL
        seen["manual"] = gs.last["HEARTBEAT"].custom_mode  # type: ignore[attr-defined]
        gs.arm()
        seen["armed"] = gs.armed()
        # the pilot flies in STABILIZE (ArduSub levels the vehicle): in MANUAL, 60 % forward thrust 8.5 cm
        # below the CG pitches this Heavy (its CB 1 cm above the CG) over
        gs.mode(0)
        gs.pump(1.0, send=gs.sticks)
        seen["forward"] = (gs.t_boot, None)
        gs.pump(4.0, send=lambda: gs.sticks(x=600))
        seen["forward"] = (seen["forward"][0], gs.t_boot)  # type: ignore[index]
        gs.pump(2.0, send=gs.sticks)
        yaw0, t0 = gs.last["ATTITUDE"].yaw, gs.t_boot  # type: ignore[attr-defined]
        gs.pump(3.0, send=lambda: gs.sticks(r=400))
        gs.pump(1.0, send=gs.sticks)
        seen["yaw"] = (t0, gs.t_boot, yaw0, gs.last["ATTITUDE"].yaw)  # type: ignore[attr-defined]
        # lockstep: the bridge stopped for 3 s of wall time, ArduSub's clock with it
        before = gs.t_boot
        os.kill(bridge.pid, signal.SIGSTOP)
        time.sleep(3.0)
        gs.pump(until=lambda: True)  # (what came before the stop)
        t_stopped = gs.t_boot
        os.kill(bridge.pid, signal.SIGCONT)
        gs.pump(0.5, send=gs.sticks)
        seen["sigstop"] = (before, t_stopped)
        gs.mode(2)  # ALT_HOLD (depth hold)
        gs.pump(until=lambda: gs.last["VFR_HUD"].alt < -5.0, send=lambda: gs.sticks(z=150))  # type: ignore[attr-defined]
        depths: list[tuple[float, float]] = []

        def depth(msg) -> None:
            if msg.get_type() == "VFR_HUD":
                depths.append((gs.t_boot, -msg.alt))

        seen["hold_start"] = gs.t_boot
        gs.pump(35.0, send=gs.sticks, record=depth)
        seen["hold"] = depths
        # motor tests: one session, motor by motor (0-based, board order), streamed at 20 Hz
        windows = []
        def test(motor: int, pwm: int):
            def send() -> None:
                gs.m.mav.command_long_send(gs.m.target_system, gs.m.target_component, M.MAV_CMD_DO_MOTOR_TEST, 0,
                                           motor, M.MOTOR_TEST_THROTTLE_PWM, pwm, 0, 1, M.MOTOR_TEST_ORDER_BOARD, 0)
                gs.sticks()  # the pilot's input goes on (ArduSub's pilot-input failsafe disarms after 3 s)
            return send

        for motor in range(8):
            start = gs.t_boot
            gs.pump(1.0, send=test(motor, 1700))
            windows.append((start, gs.t_boot))
            gs.pump(0.3, send=test(motor, 1500))  # (a tested motor keeps its PWM until told otherwise)
        seen["motor_windows"] = windows
        seen["texts"] = list(gs.texts)
        gs.pump(1.0)
    finally:
        if bridge.poll() is None:
            os.kill(bridge.pid, signal.SIGCONT)
            bridge.send_signal(signal.SIGTERM)
        stdout, stderr = bridge.communicate(timeout=WAIT)
    assert bridge.returncode in (0, 143), stderr
    with open(out / "timeseries.csv") as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    series = {n: data[:, i] for i, n in enumerate(names)}
    summary = json.loads((out / "summary.json").read_text())
    return seen, series, summary


def _window(series, t0: float, t1: float) -> np.ndarray:
    return (series["t"] >= t0) & (series["t"] <= t1)


def test_ardusub_is_a_submarine_in_manual_and_armed(flight):
    seen, _, summary = flight
    assert seen["heartbeat_type"] == M.MAV_TYPE_SUBMARINE
    assert seen["manual"] == 19 and seen["armed"]
    assert summary["sitl"]["frames"] > 0 and summary["sitl"]["malformed"] == 0


def test_forward_on_the_sticks_moves_the_vehicle_north_heading_north(flight):
    seen, s, _ = flight
    t0, t1 = seen["forward"]
    w = _window(s, t0, t1 + 1.0)
    north, east = s["north"][w], s["east"][w]
    assert abs(s["yaw"][w][0]) < math.radians(10)  # heading north at the start
    assert north[-1] - north[0] > 0.3  # moved north...
    assert abs(east[-1] - east[0]) < 0.3 * (north[-1] - north[0])  # ...not east


def test_a_yaw_input_turns_the_vehicle_the_way_ardusub_reports(flight):
    seen, s, _ = flight
    t0, t1, yaw0, yaw1 = seen["yaw"]
    w = _window(s, t0, t1)
    ours = math.remainder(s["yaw"][w][-1] - s["yaw"][w][0], 2 * math.pi)
    theirs = math.remainder(yaw1 - yaw0, 2 * math.pi)
    assert abs(ours) > math.radians(20)
    assert np.sign(ours) == np.sign(theirs) and abs(ours - theirs) < math.radians(10)


def test_alt_hold_after_a_dive_to_5_m_holds_depth_within_0_2_m_for_30_s(flight):
    seen, s, _ = flight
    t = seen["hold_start"] + 3.0  # the dive's momentum absorbed
    w = _window(s, t, t + 30.0)
    down = s["down"][w]
    assert down[0] > 4.8
    assert np.abs(down - down[0]).max() <= 0.2


def test_ardusubs_depth_equals_bulletrovs_within_5_cm(flight):
    seen, s, _ = flight
    hold = np.array(seen["hold"])
    ours = np.interp(hold[:, 0], s["t"], s["down"])
    assert np.abs(hold[:, 1] - ours).max() < 0.05


def test_each_motor_test_spins_the_thruster_ardusubs_matrix_says_the_way_it_says(flight):
    seen, s, _ = flight
    for motor, (t0, t1) in enumerate(seen["motor_windows"]):
        w = _window(s, t0 + 0.3, t1)
        spinning = [i for i in range(8) if np.abs(s[f"rpm_{i + 1}"][w]).max() > 100.0]
        assert spinning == [motor], (motor, spinning)
        for f, (axis, sign) in zip(FACTORS[motor], AXES):
            if f:
                assert np.sign(np.median(s[axis][w])) == np.sign(f * sign), (motor, axis)


def test_sigstop_of_the_bridge_freezes_ardusubs_clock(flight):
    seen, s, summary = flight
    before, after = seen["sigstop"]
    assert after - before < 0.5  # 3 s of wall time went by, ArduSub's clock did not advance
    # bulletrov's clock is the frames: every step came with a frame (SIGTERM may end the run between a
    # frame's step and its count)
    assert 0 <= summary["steps"] - summary["sitl"]["frames"] * summary["sitl"]["steps_per_frame"] <= 1
