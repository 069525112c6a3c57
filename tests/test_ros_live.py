"""The ROS bridge with the real thing (issue 10): a roscore (rosmaster) started here on a free port of
127.0.0.1 and stopped by its PID, `bulletrov ros` as a node, rostopic and a rospy controller on the other
side. Skipped, with the reason, where Debian's ROS 1 is not installed (.ci/run installs it)."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import struct
import subprocess
import sys
import textwrap
import time
import xmlrpc.client
from pathlib import Path

import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.skipif(shutil.which("rosmaster") is None or not Path("/usr/lib/python3/dist-packages/rospy").is_dir(),
                                reason="Debian's ROS 1 is not installed (apt line in docs/ros.md)")

ROOT = Path(__file__).resolve().parent.parent


from rosmaster import PATIENCE, WAIT_LONG, echo_node, finish, node, subscribed, until  # the ros_env fixture comes from rosmaster too (conftest.py)
from conftest import stderr_lines


CONTROLLER = textwrap.dedent('''
    """A depth-and-heading PD on /rov/odom, answering each odometry message with a body wrench."""
    import math, sys
    from bulletrov.ros.rosenv import import_rospy
    rospy = import_rospy()
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry

    DEPTH, YAW_NED = 7.0, math.radians(30.0)
    rospy.init_node("pd_controller")
    pub = rospy.Publisher("/rov/wrench", WrenchStamped, queue_size=10)

    def on_odom(m):
        p, q, v = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        yaw_enu = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y ** 2 + q.z ** 2))
        w = WrenchStamped()
        w.header.stamp = m.header.stamp
        w.header.frame_id = "rov/base_link"
        w.wrench.force.z = 400.0 * (-DEPTH - p.z) - 800.0 * v.linear.z          # up (FLU)
        err = math.remainder((math.pi / 2 - YAW_NED) - yaw_enu, 2 * math.pi)
        w.wrench.torque.z = 100.0 * err - 150.0 * v.angular.z
        pub.publish(w)

    rospy.Subscriber("/rov/odom", Odometry, on_odom, queue_size=10)
    rospy.spin()
''')


def test_without_ros_it_says_what_to_install(tmp_path):
    env = dict(os.environ, BULLETROV_SYSTEM_ROS="0")
    r = subprocess.run([sys.executable, "-m", "bulletrov", "ros", "demo", "--out", str(tmp_path / "o")], env=env,
                       capture_output=True, text=True, timeout=PATIENCE)
    lines = stderr_lines(r.stderr)
    assert r.returncode == 2 and len(lines) == 1 and "needs ROS 1 (rospy)" in lines[0] and "apt-get install" in lines[0]
    assert not (tmp_path / "o").exists()


def test_every_topic_type_is_echoed(ros_env, tmp_path):
    """`rostopic echo -n 1` of one topic of each message type, while the node runs paced to the wall clock
    (the altimeter, heading and velocity sensors share types with the DVL's altitude, the IMU and the DVL)."""
    sensors = [{"type": t, "rate": 10} for t in ("imu", "depth", "dvl", "altimeter", "heading", "usbl", "velocity")]
    sensors.append({"type": "camera", "rate": 2, "width": 64, "height": 48, "png": False})
    sensors.append({"type": "depth_camera", "name": "rgbd", "rate": 2, "width": 32, "height": 24, "png": False})
    sensors.append({"type": "sonar", "rate": 2, "range_bins": 64, "beams": 32, "png": False})
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "vehicle": "minerva", "world": "flat_seabed", "simulation": {"dt": 0.01, "duration": 8},
        "initial": {"position_ned": [0, 0, 15]}, "inputs": {"rpm": [0, 0, 0, 500, 500]}, "sensors": sensors,
        "environment": {"current": {"profile": [[0, 0.1, 0], [30, 0.0, 0]]}}}))
    p = node(ros_env, str(tmp_path / "s.yaml"), "--realtime", "--out", str(tmp_path / "o"), cwd=tmp_path)
    expect = {"/clock": "clock", "/rov/odom": "child_frame_id: \"rov/base_link\"", "/tf": "transforms",
              "/tf_static": "geometry_msgs/TransformStamped, length: 14", "/rov/thrusters/rpm_applied": "data", "/rov/sensors/imu": "linear_acceleration",
              "/rov/sensors/depth": "fluid_pressure", "/rov/sensors/depth/depth": "data", "/rov/sensors/dvl": "twist",
              "/rov/sensors/dvl/altitude": "max_range", "/rov/sensors/usbl": "covariance",
              "/rov/sensors/camera/image_raw": "encoding: \"rgb8\"", "/rov/sensors/camera/camera_info": "plumb_bob",
              "/rov/current": "vector", "/rov/sensors/rgbd/depth/image_raw": "encoding: \"32FC1\"",
              "/rov/sensors/sonar/image": "height: 64", "/rov/sensors/sonar/image_fan": "encoding: \"mono8\""}
    echos = {t: subprocess.Popen(["rostopic", "echo", "-n", "1", "--noarr", t], env=ros_env, stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True) for t in expect}
    got = {t: finish(e) for t, e in echos.items()}
    code, out, err = finish(p)
    assert code == 0, err
    for topic, word in expect.items():
        assert got[topic][0] == 0 and word in got[topic][1], (topic, got[topic])


@pytest.fixture()
def controller(ros_env, tmp_path):
    (tmp_path / "pd.py").write_text(CONTROLLER)
    c = subprocess.Popen([sys.executable, str(tmp_path / "pd.py")], env=ros_env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    yield c
    c.send_signal(signal.SIGINT)
    try:
        c.wait(timeout=PATIENCE)
    except subprocess.TimeoutExpired:
        c.kill()
        c.wait()


def test_an_external_controller_closes_the_loop_in_lockstep(ros_env, tmp_path, controller):
    """A rospy PD (depth 7 m, heading 30 deg) drives the vehicle through NS/wrench under --sync; two runs
    give the same bytes."""
    args = ["demo", "--sync", "--set", "inputs.rpm=[0, 0, 0, 0, 0]", "--set", "simulation.duration=60"]
    outs = []
    for i in range(2):
        out = tmp_path / f"o{i}"
        code, stdout, err = finish(node(ros_env, *args, "--out", str(out), cwd=tmp_path))
        assert code == 0, err
        outs.append(out)
    ts = np.loadtxt(outs[0] / "timeseries.csv", delimiter=",", skiprows=1)
    late = ts[:, 0] >= 40.0
    assert np.abs(ts[late, 3] - 7.0).max() < 0.1  # depth held within 0.1 m
    assert np.degrees(np.abs(ts[late, 6] - math.radians(30.0))).max() < 2.0
    assert (outs[0] / "timeseries.csv").read_bytes() == (outs[1] / "timeseries.csv").read_bytes()
    summary = json.loads((outs[0] / "summary.json").read_text())
    assert summary["status"] == "ok"


def simulated(path: Path) -> float:
    """The last time [s] in a timeseries.csv being written (0 before its first complete row)."""
    if not path.exists():
        return 0.0
    lines = path.read_bytes().split(b"\n")[1:-1]  # whole rows only
    return float(lines[-1].split(b",")[0]) if lines else 0.0


def commanded_once(ros_env, tmp_path, sets: list[str]) -> tuple[int, str]:
    """`bulletrov ros demo --wait` (no RPM of its own) into tmp_path/o, given [0, 0, 0, 700, 1000] once by
    `rostopic pub -1 --latch`; (exit code, stderr)."""
    args = [a for s in ["inputs.rpm=[0, 0, 0, 0, 0]", *sets] for a in ("--set", s)]
    p = node(ros_env, "demo", "--wait", *args, *WAIT_LONG, "--out", str(tmp_path / "o"), cwd=tmp_path)
    subscribed(ros_env, "/rov/thrusters/rpm", p)  # (the node is waiting: a latched message reaches it)
    pub = subprocess.Popen(["rostopic", "pub", "-1", "--latch", "/rov/thrusters/rpm", "std_msgs/Float64MultiArray",
                            "{data: [0, 0, 0, 700, 1000]}"], env=ros_env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    code, _, err = finish(p)
    finish(pub)
    return code, err


def test_an_open_loop_rostopic_command_moves_it_as_bulletrov_run_does(ros_env, tmp_path):
    from bulletrov.cli import main

    assert main(["run", "demo", "--out", str(tmp_path / "ref"), "--set", "simulation.duration=60", "--no-plots",
                 "--no-progress"]) == 0
    code, err = commanded_once(ros_env, tmp_path, ["ros.command_timeout=0", "simulation.duration=60"])
    assert code == 0, err
    a = np.loadtxt(tmp_path / "ref" / "timeseries.csv", delimiter=",", skiprows=1)
    b = np.loadtxt(tmp_path / "o" / "timeseries.csv", delimiter=",", skiprows=1)
    assert a.shape == b.shape and a[-1, 0] == 60.0
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-3


def test_the_thrusters_stop_after_the_command_timeout(ros_env, tmp_path):
    code, err = commanded_once(ros_env, tmp_path, ["ros.command_timeout=1.5", "simulation.duration=4"])
    assert code == 0, err
    ts = np.loadtxt(tmp_path / "o" / "timeseries.csv", delimiter=",", skiprows=1)
    rpm4 = ts[:, 16]
    assert (rpm4[ts[:, 0] < 1.5 - 1e-9] == 700).all() and (rpm4[ts[:, 0] >= 1.5 + 1e-9] == 0).all()


def test_sync_without_a_controller_stops_naming_the_topic(ros_env, tmp_path):
    """Someone subscribes to the odometry but nobody commands: exit 1 after ros.sync_timeout, log kept."""
    echo = subprocess.Popen(["rostopic", "echo", "/rov/odom"], env=ros_env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    subscribed(ros_env, "/rov/odom", echo)  # (the node's 2 s are for the command, not for rostopic to start)
    try:
        code, out, err = finish(node(ros_env, "demo", "--sync", "--set", "ros.sync_timeout=2", "--out",
                                     str(tmp_path / "o"), cwd=tmp_path))
    finally:
        echo.send_signal(signal.SIGINT)
        finish(echo)
    lines = stderr_lines(err)
    assert code == 1 and len(lines) == 1 and "/rov/thrusters/rpm or /rov/wrench" in lines[0]
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == "error"


def test_bulletrov_control_on_a_played_bag_publishes_the_rpm_of_the_run(ros_env, tmp_path):
    """The DP module of dp_current, alone as a ROS node, fed the odometry of a recorded run by
    `rosbag play`, commands the RPM the in-process run applied at each of its ticks."""
    from bulletrov.cli import main

    ref = tmp_path / "ref"
    assert main(["run", "dp_current", "--out", str(ref), "--set", "simulation.duration=20", "--set",
                 "output.bag=ros1", "--no-plots", "--no-progress"]) == 0
    ctl = subprocess.Popen([sys.executable, "-m", "bulletrov", "control", "dp_current", "--duration", "19.9",
                            "--idle", "5"], env=ros_env, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    assert "bulletrov control:" in ctl.stderr.readline()  # (subscribed)
    echo = subprocess.Popen(["rostopic", "echo", "-p", "/rov/thrusters/rpm"], env=ros_env, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    odom = subprocess.Popen(["rostopic", "echo", "-p", "/rov/odom"], env=ros_env, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    subscribed(ros_env, "/rov/thrusters/rpm", echo, echo_node(echo))
    subscribed(ros_env, "/rov/odom", odom, echo_node(odom))
    play = subprocess.run(["rosbag", "play", "-q", "-d", "2", "-r", "4", str(ref / "run.bag")], env=ros_env,
                          capture_output=True, text=True, timeout=PATIENCE)
    assert play.returncode == 0, play.stderr
    code, _, err = finish(ctl)
    assert code == 0, err
    echo.send_signal(signal.SIGINT)
    lines = finish(echo)[1].strip().splitlines()
    header = lines[0].split(",")
    cols = [header.index(f"field.data{i}") for i in range(5)]
    got = np.array([[float(line.split(",")[c]) for c in cols] for line in lines[1:]])
    ts = np.loadtxt(ref / "timeseries.csv", delimiter=",", skiprows=1)
    want = ts[:200, 13:18]  # the RPM applied from each tick (t = 0, 0.1, ..., 19.9 s)
    assert got.shape == want.shape
    assert np.abs(got - want).max() < 1e-6 * max(1.0, np.abs(want).max())
    # and the played odometry is the run's timeseries (50 Hz in the bag, every fifth row at 10 Hz)
    odom.send_signal(signal.SIGINT)
    lines = finish(odom)[1].strip().splitlines()
    header = lines[0].split(",")
    cols = [header.index(f"field.{c}") for c in ("header.stamp", "pose.pose.position.x", "pose.pose.position.y",
                                                    "pose.pose.position.z")]
    played = np.array([[float(line.split(",")[c]) for c in cols] for line in lines[1:]])
    rows = {int(round(t * 10)): r for t, r in zip(ts[:, 0], ts)}  # (rostopic's Python echo drops some)
    matched = 0
    for stamp_ns, e, n, u in played:
        k = stamp_ns * 1e-8
        if abs(k - round(k)) < 1e-6 and int(round(k)) in rows:
            r = rows[int(round(k))]
            assert (e, n, -u) == pytest.approx((r[2], r[1], r[3]), abs=1e-9)
            matched += 1
    assert matched >= 10


def test_ctrl_c_ends_the_node_as_an_interrupted_run(ros_env, tmp_path):
    """SIGINT while the node paces itself to the wall clock (between two steps): exit 130, one line,
    the outputs finished with status interrupted."""
    p = node(ros_env, "demo", "--realtime", "--out", str(tmp_path / "o"), cwd=tmp_path)
    until(lambda: simulated(tmp_path / "o" / "timeseries.csv") > 1.5 or p.poll() is not None, "1.5 s simulated")
    p.send_signal(signal.SIGINT)
    code, out, err = finish(p)
    lines = stderr_lines(err)
    assert code == 130 and len(lines) == 1 and "interrupted at t =" in lines[0]
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["simulated_time"] > 1.0


def test_rosbag_record_of_every_topic_holds_the_runs_own_bag(ros_env, tmp_path):
    """`rosbag record -a` (Debian's roscpp recorder) connected to every topic of a node run with
    `--bag ros1` (seabed_sensors driven onto the seabed, so contacts too): each topic the node advertised
    carries every message the run wrote into its own bag,
    byte for byte apart from the header's seq (numbered 1, 2, ... by the publisher), and the odometry
    in it is the run's timeseries."""
    from rosbags.rosbag1 import Reader

    from bulletrov.ros.messages import ros1_typestore

    proxy = xmlrpc.client.ServerProxy(ros_env["ROS_MASTER_URI"])
    if proxy.hasParam("/test", "/use_sim_time")[2]:  # (a recorder on sim time finds new topics only while
        proxy.deleteParam("/test", "/use_sim_time")    # /clock runs: on wall time, before the run starts)
    live_bag = tmp_path / "live.bag"
    recorder = subprocess.Popen(["rosbag", "record", "-a", "-O", str(live_bag), "__name:=test_record"], env=ros_env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sets = ["simulation.duration=6", "ros.command_timeout=0", "ros.sync_timeout=60",
            "initial.position_ned=[0, 0, 19]", "inputs.wrench_body=[0, 0, 300, 0, 0, 0]"]  # (onto the seabed)
    # (paced to the wall clock: free-running on a loaded machine, the recorder's own queues of 100 messages
    # a topic may overflow, which the benchmark counts; here every message must arrive)
    p = node(ros_env, "seabed_sensors", "--wait", "--realtime", "--bag", "ros1",
             *[a for s in sets for a in ("--set", s)], "--out", str(tmp_path / "o"), cwd=tmp_path)
    topics = ["/rov/odom", "/tf", "/clock", "/rov/thrusters/rpm_applied", "/rov/contacts"] + \
        [f"/rov/sensors/{s}" for s in ("imu", "dvl", "dvl/altitude", "depth", "depth/depth", "altimeter", "heading",
                                        "usbl", "pose", "velocity")]
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            _, _, (_, subs, _) = proxy.getSystemState("/test")
            have = {t for t, nodes in subs if "/test_record" in nodes}
            if all(t in have for t in topics):
                break
            time.sleep(0.1)
        else:
            pytest.fail(f"the recorder did not subscribe to {sorted(set(topics) - have)}")
        time.sleep(2.0)  # (its TCP connections)
        pub = subprocess.run(["rostopic", "pub", "-1", "/rov/thrusters/rpm", "std_msgs/Float64MultiArray",
                              "{data: [0, 0, 0, 600, 620]}"], env=ros_env, capture_output=True, timeout=60)
        assert pub.returncode == 0
        code, _, err = finish(p)
        assert code == 0, err
        time.sleep(1.0)
    finally:
        recorder.send_signal(signal.SIGINT)
        finish(recorder, timeout=30)
    for _ in range(300):  # (rosbag's wrapper exits at once; its recorder closes the bag after it)
        if live_bag.exists():
            break
        time.sleep(0.1)

    def read(path):
        out: dict[str, list] = {}
        with Reader(path) as reader:
            for conn, _, raw in reader.messages():
                out.setdefault(conn.topic, []).append((conn.msgtype, bytes(raw)))
        return out

    assert live_bag.exists(), sorted(p.name for p in tmp_path.iterdir())
    live, own = read(live_bag), read(tmp_path / "o" / "run.bag")
    assert set(topics) - {"/clock"} <= set(own) and len(own["/rov/contacts"]) > 10
    has_header = {"nav_msgs/msg/Odometry", "sensor_msgs/msg/Imu", "sensor_msgs/msg/FluidPressure",
                  "sensor_msgs/msg/Range", "geometry_msgs/msg/TwistWithCovarianceStamped",
                  "geometry_msgs/msg/PoseWithCovarianceStamped", "geometry_msgs/msg/PoseStamped",
                  "gazebo_msgs/msg/ContactsState"}
    for topic, messages in own.items():
        got = live[topic]
        if topic == "/rov/odom":  # (the odometry published at t = 0 before the recorder connected, by --wait)
            got = got[-len(messages):]
        assert len(got) == len(messages), topic
        for i, ((msgtype, a), (_, b)) in enumerate(zip(got, messages)):
            if msgtype in has_header:
                assert struct.unpack("<I", a[:4])[0] == struct.unpack("<I", got[0][1][:4])[0] + i, topic  # seq
                a = b"\0\0\0\0" + a[4:]
            assert a == b, (topic, i)
    # the clock: every 50 Hz step, 0 to 6 s; the odometry: the timeseries' values
    store = ros1_typestore()
    clock = [store.deserialize_ros1(raw, t).clock for t, raw in live["/clock"]]
    assert [c.sec * 10**9 + c.nanosec for c in clock][-301:] == [k * 20_000_000 for k in range(301)]
    ts = np.loadtxt(tmp_path / "o" / "timeseries.csv", delimiter=",", skiprows=1)
    odom = [store.deserialize_ros1(raw, t) for t, raw in live["/rov/odom"]]
    by_t = {round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 6): m for m in odom}
    assert len(odom) >= 301 and len(ts) == 121
    for row in ts[::2]:  # (the timeseries at 20 Hz, the odometry at 50 Hz: every 0.1 s both)
        p = by_t[round(row[0], 6)].pose.pose.position
        assert (p.x, p.y, p.z) == pytest.approx((row[2], row[1], -row[3]), abs=1e-8)


def test_a_ros_node_drives_the_thrusters_through_a_mapped_bus_topic(ros_env, tmp_path):
    """The bus bridge both ways, live: `ros.subscribe` feeds rpm/external (the thruster topic of the
    control section) from a ROS topic, `ros.publish` sends a bus topic (nav/truth) out as Odometry."""
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "vehicle": "minerva", "world": "open_water", "simulation": {"dt": 0.01, "duration": 3},
        "initial": {"position_ned": [0, 0, 5]},
        "control": {"thrusters": "rpm/external", "modules": [  # (the DP's own RPM goes nowhere)
            {"type": "dp", "name": "dp", "rate": 10, "setpoint": {"position_ned": [0, 0, 5], "heading_deg": 0}}]},
        "ros": {"subscribe": {"rpm/external": "/my_controller/rpm"}, "publish": {"nav/truth": "/rov/truth"}}}))
    echo = subprocess.Popen(["rostopic", "echo", "-n", "1", "/rov/truth"], env=ros_env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    p = node(ros_env, str(tmp_path / "s.yaml"), "--wait", "--realtime", "--set", "ros.command_timeout=0", *WAIT_LONG,
             "--out", str(tmp_path / "o"), cwd=tmp_path)
    subscribed(ros_env, "/my_controller/rpm", p)
    pub = subprocess.Popen(["rostopic", "pub", "-1", "--latch", "/my_controller/rpm", "std_msgs/Float64MultiArray",
                            "{data: [0, 0, 0, 700, 1000]}"], env=ros_env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    code, out, err = finish(p)
    finish(pub)
    echoed = finish(echo)
    assert code == 0, err
    ts = np.loadtxt(tmp_path / "o" / "timeseries.csv", delimiter=",", skiprows=1)
    assert (ts[:, 16] == 700).all() and (ts[:, 17] == 1000).all()  # from the first tick on
    assert echoed[0] == 0 and 'child_frame_id: "rov/base_link"' in echoed[1] and "frame_id: \"odom\"" in echoed[1]
