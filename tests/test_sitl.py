"""bulletrov as ArduPilot SITL's JSON physics backend, without the firmware: the packets (SIM_JSON.cpp's
layout), the servo map of the BlueROV2 Heavy against ArduSub's motor matrix (AP_Motors6DOF.cpp), the
vehicle file's ``ardusub:`` section, and the bridge in lockstep with a stand-in for SITL on loopback.
The firmware itself: tests/test_sitl_ardusub.py."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from bulletrov.config import load_vehicle
from bulletrov.errors import ConfigError
from bulletrov.sitl.protocol import MAGIC_16, MAGIC_32, Refused, ServoPacket, parse_servo_packet, servo_packet, \
    state_reply, steps_per_frame

ROOT = Path(__file__).resolve().parents[1]

#: ArduSub's vectored_6dof frame, AP_Motors6DOF::setup_motors (ArduPilot master): per motor roll, pitch,
#: yaw, throttle, forward, lateral factor
VECTORED_6DOF = [
    (0, 0, 1, 0, -1, 1), (0, 0, -1, 0, -1, -1), (0, 0, -1, 0, 1, 1), (0, 0, 1, 0, 1, -1),
    (1, -1, 0, -1, 0, 0), (-1, -1, 0, -1, 0, 0), (1, 1, 0, -1, 0, 0), (-1, 1, 0, -1, 0, 0)]
#: each factor's body wrench axis (X Y Z K M N) and the sign of a positive demand on it (throttle up: -Z)
FACTOR_AXES = [(3, 1.0), (4, 1.0), (5, 1.0), (2, -1.0), (0, 1.0), (1, 1.0)]


# -- the packets ------------------------------------------------------------------------------------

def test_a_servo_packet_reads_as_sitl_writes_it():
    pwm = list(range(1100, 1900, 50))
    raw = servo_packet(1200, 77, pwm)
    assert len(raw) == 40 and int.from_bytes(raw[:2], "little") == MAGIC_16
    assert parse_servo_packet(raw) == ServoPacket(1200, 77, tuple(pwm))
    raw32 = servo_packet(1200, 78, [1500] * 32)
    assert len(raw32) == 72 and int.from_bytes(raw32[:2], "little") == MAGIC_32
    assert parse_servo_packet(raw32).pwm_us == (1500,) * 32


@pytest.mark.parametrize("raw, kind", [
    (b"", "foreign"), (b"hello world, not SITL", "foreign"), (servo_packet(1200, 1, [1500] * 16)[:39], "malformed"),
    (servo_packet(1200, 1, [1500] * 16) + b"\0", "malformed"), (servo_packet(0, 1, [1500] * 16), "malformed"),
    (servo_packet(1200, 1, [1500] * 32)[:40], "malformed")])
def test_anything_else_is_refused_with_a_reason(raw, kind):
    got = parse_servo_packet(raw)
    assert isinstance(got, Refused) and got.kind == kind and got.reason


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=100))
def test_no_datagram_makes_the_parser_raise(raw):
    assert isinstance(parse_servo_packet(raw), (ServoPacket, Refused))


def test_the_reply_has_no_spaces_and_reads_back_as_sitl_stores_each_field():
    """SIM_JSON.h: the timestamp and the position are doubles (read back exactly), gyro, accel_body,
    velocity, the quaternion and the rangefinders floats (read back to the float SITL stores)."""
    g, a, p, v, q = [0.1, -0.2, 1 / 3], [0.0, 0.0, -9.82], [1.5, -2.25, 1 / 7], [0.3, 0.0, -1e-9], [1.0, 0.0, 0.0, 0.0]
    raw = state_reply(12.345, g, a, p, v, q, [None, 7.25])
    text = raw.decode()
    assert text.startswith("\n{") and text.endswith("}\n") and " " not in text
    got = json.loads(text)
    assert set(got) == {"timestamp", "imu", "position", "velocity", "quaternion", "rng_2"}  # no echo: no rng_1
    assert got["timestamp"] == 12.345 and got["position"] == p
    f32 = lambda xs: np.float32(xs).tolist()  # noqa: E731
    assert f32(got["imu"]["gyro"]) == f32(g) and f32(got["imu"]["accel_body"]) == f32(a)
    assert f32(got["velocity"]) == f32(v) and f32(got["quaternion"]) == f32(q) and f32(got["rng_2"]) == f32(7.25)
    # SITL finds a key and skips `":` (strlen(key) + 2) before its number or vector
    assert '"timestamp":12.345' in text and '"gyro":[0.1,' in text
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError):
            state_reply(bad, g, a, p, v, q)
        with pytest.raises(ValueError):
            state_reply(1.0, g, a, p, v, q, [bad])


def test_steps_per_frame_follow_sitl_frame_period():
    assert steps_per_frame(1000, 0.001) == 1
    assert steps_per_frame(1200, 0.001) == 1  # SITL then settles at 1000 Hz (it adapts to the replies' time)
    assert steps_per_frame(100, 0.001) == 10
    assert steps_per_frame(400, 0.01) == 1


# -- the vehicle's ArduSub side ---------------------------------------------------------------------

def test_every_heavy_servo_pushes_the_way_ardusubs_motor_matrix_asks():
    """Motor n's factors say which way a positive output of motor n must push the vehicle (yaw +1:
    yaw right, forward -1: back, ...). Through the vehicle file's servo map, the thruster it drives,
    with its sign, must give a wrench with those signs on every axis the motor acts on."""
    v = load_vehicle("bluerov2_heavy")
    sub = v.ardusub
    assert sub.frame == "vectored_6dof" and sub.frame_config == 2
    allocation = v.thrusters.allocation_matrix()
    for entry in sub.servos:
        factors = VECTORED_6DOF[entry.servo - 1]
        wrench = entry.sign * allocation[:, entry.thruster - 1]
        for f, (axis, positive) in zip(factors, FACTOR_AXES):
            if f != 0:
                assert np.sign(wrench[axis]) == np.sign(f * positive), (entry, axis)


def test_the_pwm_map_is_the_t200_datasheet():
    from bulletrov.sitl.command import servo_map

    v = load_vehicle("bluerov2_heavy")
    m = servo_map(v.ardusub, 8)
    assert np.all(m.commands([1500] * 16) == 0.0)
    assert np.all(m.commands([1520] * 16) == 0.0)  # inside the dead band 1472-1528 us
    assert np.all(m.commands([0] * 16) == 0.0)  # a servo not in use
    got = m.commands([1900] + [1100] + [1500] * 14)
    assert got[0] == -3533.0 and got[1] == 3465.0  # sign -1: servo 1 at 1900 us, thruster 1 backwards
    assert got[2:].tolist() == [0.0] * 6


@pytest.mark.parametrize("patch, key, words", [
    ({"frame": "hexa"}, "ardusub.frame", "vectored_6dof"),
    ({"servos": [{"servo": 1, "thruster": 1, "sign": 1}] * 8}, "ardusub.servos", "more than once"),
    ({"servos": [{"servo": i, "thruster": i + 1, "sign": 1} for i in range(1, 9)]}, "ardusub", "thruster 9"),
    ({"servos": [{"servo": 1, "thruster": 1, "sign": 2}]}, "ardusub.servos.0.sign", ""),
    ({"pwm_to_command": {"pwm_us": [1100, 1900], "command": [0, 100]}}, "ardusub.pwm_to_command.command", "1500"),
    ({"params": "nowhere.parm"}, "ardusub.params", "not found"),
])
def test_a_bad_ardusub_section_is_one_line_naming_the_key(patch, key, words):
    raw = {"base": "bluerov2_heavy", "ardusub": patch}
    with pytest.raises(ConfigError) as e:
        load_vehicle(raw, relative_to=ROOT / "vehicles", file_label="v.yaml")
    text = str(e.value)
    assert "\n" not in text and key in text and words in text, text


# -- the bridge, with a stand-in for SITL -----------------------------------------------------------

def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _sitl_cli(tmp_path: Path, port: int, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "bulletrov", "sitl", "bluerov2_ardusub", "--port", str(port),
                             "--out", str(tmp_path / "run"), "--no-plots", "--set", "sensors=[{type: imu, rate: 1000}, "
                             "{type: altimeter, rate: 10}]", *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)


def _wait_for_line(proc: subprocess.Popen, words: str) -> str:
    assert proc.stdout is not None
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if words in line:
            return line
        if not line and proc.poll() is not None:
            raise AssertionError(f"exited {proc.returncode}: {proc.stderr.read() if proc.stderr else ''}")
    raise AssertionError(f"no line with {words!r}")


def test_the_bridge_steps_in_lockstep_and_ends_when_sitl_stops(tmp_path):
    """One frame per new packet (1 ms: the scenario's step), each answered with the sample at the start
    of the frame's step, timestamped with bulletrov's clock after the frame (the first at one step, never
    0: SITL reads a clock of 0 as "not stopped" and ArduSub would boot on the wall clock,
    AP_HAL_SITL/system.cpp micros64), the same reply again for a repeated frame count without a
    step (one that reached the bridge after the reply: the reply lost), nothing while no packet comes; foreign and malformed
    packets counted and ignored; SITL silent for --idle: the run ends (status ended, exit 0) with its
    folder written."""
    port = _free_port()
    proc = _sitl_cli(tmp_path, port, "--idle", "2", "--timeout", "600")
    try:
        _wait_for_line(proc, "waiting for ArduSub SITL")
        sitl = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sitl.settimeout(600)
        replies = []
        for count in range(1, 201):
            sitl.sendto(servo_packet(1000, count, [1700] * 8 + [1500] * 8), ("127.0.0.1", port))
            replies.append(json.loads(sitl.recv(4096)))
        again = servo_packet(1000, 200, [1900] * 8 + [1500] * 8)  # SITL re-sends a frame it has no reply for
        time.sleep(1.0)  # (as SITL does, a second later: after the reply, it cannot have crossed it)
        sitl.sendto(again, ("127.0.0.1", port))
        repeat = json.loads(sitl.recv(4096))
        sitl.sendto(b"not a servo packet", ("127.0.0.1", port))
        sitl.sendto(servo_packet(1000, 201, [1500] * 16)[:30] + b"\0" * 12, ("127.0.0.1", port))
        # a servo packet with 1000 bytes after it: longer than the bridge's buffer, cut, still refused
        sitl.sendto(servo_packet(1000, 201, [1500] * 32) + b"\0" * 1000, ("127.0.0.1", port))
        time.sleep(0.5)  # nothing more: the simulation waits
        sitl.sendto(servo_packet(1000, 201, [1700] * 8 + [1500] * 8), ("127.0.0.1", port))
        last = json.loads(sitl.recv(4096))
        sitl.close()
        out, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    times = [r["timestamp"] for r in replies]
    assert times == pytest.approx([0.001 * (k + 1) for k in range(200)], abs=1e-12)
    assert repeat == replies[-1]
    assert last["timestamp"] == pytest.approx(0.201, abs=1e-12)  # the wait took no simulated time
    # 1700 us: every thruster at 2129 RPM against its direction; the verticals (sign -1) push down
    assert replies[-1]["velocity"][2] > 0 and replies[-1]["position"][2] > 0
    # at rest, level at the start: SITL's specific force (0, 0, -g) from the IMU sensor, with its noise
    assert replies[0]["imu"]["accel_body"] == pytest.approx([0, 0, -9.82], abs=0.2)
    assert replies[0]["quaternion"] == pytest.approx([1, 0, 0, 0], abs=1e-9)
    assert replies[0]["rng_1"] == pytest.approx(20.0 - 0.18, abs=0.05)  # the altimeter 18 cm below the CO
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "ended" and summary["steps"] == 201
    s = summary["sitl"]
    assert (s["frames"], s["repeated"], s["foreign"], s["malformed"]) == (201, 1, 2, 1)
    rows = np.loadtxt(tmp_path / "run" / "timeseries.csv", delimiter=",", skiprows=1)
    assert rows[-1, 0] == pytest.approx(0.2, abs=1e-9)  # output.rate 50: a row every 20 steps
    assert "no packet for 2 s" in out


def test_a_repeat_that_crossed_the_reply_is_never_answered_however_late_the_bridge_reads_it():
    """SITL re-sends a frame after a second without its reply (SIM_JSON.cpp ``recv_fdm``) and takes the
    next reply it reads as its frame's. A re-send that reached the bridge before the reply went crossed
    it: answering it too would give SITL a second copy, taken as the next frame's reply (a frame's shift
    for the rest of the run). It is not answered when the bridge reads it 0.6 s after its reply (a loaded
    machine, a SIGSTOP: the wall-clock rule before, 0.5 s after the reply, answered it); one that
    arrived after the reply (the reply lost) is."""
    from bulletrov.config import load_scenario
    from bulletrov.simulation import Simulation
    from bulletrov.sitl.bridge import MAX_DATAGRAM, Bridge, open_socket
    from bulletrov.sitl.command import servo_map

    scenario = load_scenario("bluerov2_ardusub", ["sensors=[{type: imu, rate: 1000}]"])
    sim = Simulation(scenario, keep=False)
    sock, sitl = open_socket(0), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    bridge = Bridge(sim, sock, servo_map(scenario.vehicle.ardusub, sim.model.n_thrusters), sim.sensors[0], [])
    try:
        sitl.settimeout(600)
        frame = servo_packet(1000, 1, [1500] * 16)
        sitl.sendto(frame, sock.getsockname())
        sitl.sendto(frame, sock.getsockname())  # re-sent before the reply went: the two cross
        assert bridge.handle(*sock.recvfrom(MAX_DATAGRAM))
        reply = sitl.recv(4096)
        time.sleep(0.6)  # the bridge reads the re-send late
        assert not bridge.handle(*sock.recvfrom(MAX_DATAGRAM))
        sitl.setblocking(False)
        with pytest.raises(BlockingIOError):  # one reply for the frame
            sitl.recv(4096)
        sitl.settimeout(600)
        sitl.sendto(frame, sock.getsockname())  # re-sent after the reply: SITL never had it
        assert not bridge.handle(*sock.recvfrom(MAX_DATAGRAM))
        assert sitl.recv(4096) == reply
        assert (bridge.stats.frames, bridge.stats.repeated) == (1, 2)
    finally:
        bridge.close()
        sock.close()
        sitl.close()
        sim.close()


def test_no_sitl_is_one_line_and_exit_2(tmp_path):
    """Nothing sends: one line, exit 2, nothing written; the ArduSub command line printed meanwhile hands
    it the --params files after the vehicle's, by their absolute paths (SITL starts in a folder of its
    own). A --params file that is not there: one line naming --params, exit 2."""
    (tmp_path / "extra.parm").write_text("LOG_BACKEND_TYPE 0\n")
    proc = _sitl_cli(tmp_path, _free_port(), "--timeout", "0.5", "--params", "extra.parm")
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 2
    assert err.strip().count("\n") == 0 or "compiling" in err, err
    assert "no servo packet from ArduSub SITL within 0.5 s" in err
    assert not (tmp_path / "run" / "summary.json").exists()
    assert f"bluerov2_heavy.parm,{tmp_path.resolve() / 'extra.parm'}" in out, out
    proc = _sitl_cli(tmp_path, _free_port(), "--params", "missing.parm")
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 2 and err.strip().count("\n") == 0, err
    assert "--params" in err and "missing.parm" in err


def test_two_vehicles_step_together_once_both_sitls_have_sent_their_frame(tmp_path):
    """A vehicles: scenario, one SITL instance per vehicle on its own port (9002 + 10 (N + i)): no step
    while only one has sent; both answered with their own vehicle's state at the same time."""
    base = 4000 + os.getpid() % 400  # instance: ports 9002 + 10 N and + 10 (N + 1), clear of other tests
    ports = [9002 + 10 * base, 9002 + 10 * (base + 1)]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "bulletrov", "sitl", "two_bluerov2_ardusub", "--instance",
                             str(base), "--out", str(tmp_path / "run"), "--no-plots", "--idle", "2", "--timeout",
                             "600"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    try:
        _wait_for_line(proc, "waiting for ArduSub SITL for rov2")
        sitls = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in ports]
        for s in sitls:
            s.settimeout(600)
        got = []
        for count in range(1, 51):
            sitls[0].sendto(servo_packet(500, count, [1500] * 16), ("127.0.0.1", ports[0]))
            if count == 1:
                sitls[0].settimeout(0.5)
                with pytest.raises(socket.timeout):  # rov2's SITL has not sent: the world waits
                    sitls[0].recv(4096)
                sitls[0].settimeout(600)
            sitls[1].sendto(servo_packet(500, count, [1700] * 8 + [1500] * 8), ("127.0.0.1", ports[1]))
            got.append([json.loads(s.recv(4096)) for s in sitls])
        for s in sitls:
            s.close()
        out, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert [a["timestamp"] for a, _ in got] == [b["timestamp"] for _, b in got]
    assert got[-1][0]["timestamp"] == pytest.approx(0.100, abs=1e-12)  # 50 frames of 2 ms: the 50th's end
    a, b = got[-1]
    assert a["position"][1] == pytest.approx(0.0, abs=1e-6) and b["position"][1] == pytest.approx(5.0, abs=1e-3)
    assert b["position"][2] > a["position"][2]  # rov2's verticals at 1700 us push it down, rov1's are stopped
    summary = json.loads((tmp_path / "run" / "rov2" / "summary.json").read_text())
    assert summary["status"] == "ended" and summary["sitl"]["frames"] == 50


def test_a_script_holds_simulated_time_and_sitl_gets_one_reply_per_frame(tmp_path):
    """--control: the run holds at the first reply until the script's first ``until``; then answers
    frames until the reply's timestamp reaches the script's time, holds that reply (SITL's re-sent packet
    meanwhile counted, not answered) and tells the script ``held T FRAMES``; the next ``until`` releases
    it: SITL gets exactly one reply per frame. Anything else on the control port: an error line."""
    port, control = _free_port(), _free_port()
    proc = _sitl_cli(tmp_path, port, "--idle", "2", "--timeout", "600", "--control", str(control))
    try:
        _wait_for_line(proc, "send 'until T'")
        sitl, script = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
        sitl.settimeout(600)
        script.settimeout(600)
        frame = servo_packet(1000, 1, [1500] * 16)
        sitl.sendto(frame, ("127.0.0.1", port))
        sitl.settimeout(0.5)
        with pytest.raises(socket.timeout):  # held at the first reply: no script has spoken yet
            sitl.recv(4096)
        script.sendto(b"go on", ("127.0.0.1", control))
        assert script.recv(256).startswith(b"error: expected 'until SECONDS'")
        script.sendto(b"until 0", ("127.0.0.1", control))
        assert script.recv(256).split() == [b"held", b"0.001", b"1"]  # (still held: t = 0 is passed)
        script.sendto(b"until 0.0095", ("127.0.0.1", control))
        sitl.settimeout(600)
        replies = [json.loads(sitl.recv(4096))]
        count = 1
        while True:
            count += 1
            sitl.sendto(servo_packet(1000, count, [1500] * 16), ("127.0.0.1", port))
            sitl.settimeout(0.5)
            try:
                replies.append(json.loads(sitl.recv(4096)))
            except socket.timeout:
                break
            finally:
                sitl.settimeout(600)
        held = script.recv(256).split()
        sitl.sendto(servo_packet(1000, count, [1500] * 16), ("127.0.0.1", port))  # SITL re-sends meanwhile
        script.sendto(b"until inf", ("127.0.0.1", control))
        late = json.loads(sitl.recv(4096))
        sitl.settimeout(0.5)
        with pytest.raises(socket.timeout):  # one reply for the held frame, not one per packet
            sitl.recv(4096)
        sitl.close()
        script.close()
        out, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert [r["timestamp"] for r in replies] == pytest.approx([0.001 * (k + 1) for k in range(9)], abs=1e-12)
    assert held[0] == b"held" and float(held[1]) == pytest.approx(0.010, abs=1e-12) and held[2] == b"10"
    assert count == 10  # the 10th frame's reply (t = 0.010 >= 0.0095) was held
    assert late["timestamp"] == pytest.approx(0.010, abs=1e-12)
    s = json.loads((tmp_path / "run" / "summary.json").read_text())["sitl"]
    assert (s["frames"], s["repeated"], s["holds"]) == (10, 1, 2)


def test_a_reply_to_a_sitl_that_has_gone_is_lost_and_the_next_sitl_gets_its_own():
    """The replies' connected socket hears of a SITL that has gone (ICMP port unreachable) and says so at
    its next send: that reply, to a SITL restarted on another port, still goes."""
    from bulletrov.sitl.bridge import ReplySocket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gone:
        gone.bind(("127.0.0.1", 0))
        gone_addr = gone.getsockname()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as restarted:
        restarted.bind(("127.0.0.1", 0))
        restarted.settimeout(600)
        replies = ReplySocket()
        try:
            replies.send(b"to the first", gone_addr)
            time.sleep(0.05)  # (the kernel's port unreachable comes back)
            replies.send(b"again to the first", gone_addr)
            time.sleep(0.05)
            replies.send(b"to the second", restarted.getsockname())
            assert restarted.recv(64) == b"to the second"
        finally:
            replies.close()
