"""ROS bags of a run (issue 10): written with rosbags while the run goes, read back with rosbags and the
mcap ROS 2 decoder; `rosbag info` / `rosbag check` of Debian's ROS 1 where it is installed."""

from __future__ import annotations

import math
import shutil
import subprocess

import numpy as np
import pytest

from bulletrov.cli import main

pytest.importorskip("rosbags")

SHORT = ["--set", "simulation.duration=3", "--no-progress", "--no-plots"]


def ros1_messages(path):
    from rosbags.rosbag1 import Reader

    from bulletrov.ros.messages import ros1_typestore

    store = ros1_typestore()
    out: dict[str, list] = {}
    with Reader(path) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, store.deserialize_ros1(raw, conn.msgtype)))
    return out


def test_a_ros1_bag_holds_the_odometry_of_the_timeseries(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "lawnmower_ekf", "--out", str(out), "--set", "output.bag=ros1", *SHORT]) == 0
    msgs = ros1_messages(out / "run.bag")
    ts = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    odom = msgs["/rov/odom"]
    assert len(odom) == 151  # 50 Hz for 3 s, both ends
    by_t = {round(r[0], 6): r for r in ts}
    for stamp, m in odom[::10]:
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        assert stamp == max(1, round(t * 1e9)) and m.child_frame_id == "rov/base_link" and m.header.frame_id == "odom"
        row = by_t[round(t, 6)]
        p = m.pose.pose.position  # ENU = (east, north, -down)
        assert (p.x, p.y, p.z) == pytest.approx((row[2], row[1], -row[3]), abs=1e-9)
        v = m.twist.twist.linear  # FLU = (u, -v, -w)
        assert (v.x, v.y, v.z) == pytest.approx((row[7], -row[8], -row[9]), abs=1e-9)
        q = m.pose.pose.orientation  # yaw ENU = pi/2 - yaw NED
        yaw_enu = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y ** 2 + q.z ** 2))
        assert math.remainder(yaw_enu - (math.pi / 2 - row[6]), 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    imu = msgs["/rov/sensors/imu"]
    assert len(imu) == 151 and imu[0][1].header.frame_id == "rov/imu_link"  # 50 Hz
    g = imu[0][1].linear_acceleration  # specific force at rest, FLU: +g up
    assert g.z == pytest.approx(9.81, abs=0.1) and imu[0][1].orientation_covariance[0] == -1.0
    assert imu[0][1].angular_velocity_covariance[0] > 0  # from the configured noise
    statics = msgs["/tf_static"][0][1].transforms
    assert {t.child_frame_id for t in statics} >= {"odom_ned", "rov/base_link_frd", "rov/imu_link", "rov/dvl_link"}


@pytest.mark.skipif(shutil.which("rosbag") is None, reason="Debian's ROS 1 (rosbag) is not installed")
def test_debians_rosbag_accepts_the_bag(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "lawnmower_ekf", "--out", str(out), "--set", "output.bag=ros1", *SHORT]) == 0
    info = subprocess.run(["rosbag", "info", str(out / "run.bag")], capture_output=True, text=True, timeout=600)
    assert info.returncode == 0 and "nav_msgs/Odometry" in info.stdout and "sensor_msgs/Imu" in info.stdout
    check = subprocess.run(["rosbag", "check", str(out / "run.bag")], capture_output=True, text=True, timeout=600)
    assert check.returncode == 0 and "does not need any migrations" in check.stdout


def test_a_ros2_bag_reads_back_with_the_mcap_ros2_decoder(tmp_path):
    pytest.importorskip("mcap_ros2")
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = tmp_path / "o"
    assert main(["run", "lawnmower_ekf", "--out", str(out), "--set", "output.bag=ros2", *SHORT]) == 0
    assert (out / "rosbag2" / "metadata.yaml").is_file()
    counts: dict[str, int] = {}
    last = None
    with open(out / "rosbag2" / "rosbag2.mcap", "rb") as f:
        for schema, channel, message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/rov/odom":
                last = decoded
                assert schema.name == "nav_msgs/msg/Odometry"
    assert counts["/rov/odom"] == 151 and counts["/rov/sensors/imu"] == 151 and counts["/rov/sensors/dvl"] == 16
    ts = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert last.pose.pose.position.x == pytest.approx(ts[-1, 2], abs=1e-9)


def test_bus_topics_go_into_the_bag_as_mapped(tmp_path):
    out = tmp_path / "o"
    mapping = "ros.publish={nav/estimate: /rov/ekf/odom, guidance/los_b: /rov/guidance, rpm/path: /rov/rpm}"
    assert main(["run", "lawnmower_ekf", "--out", str(out), "--set", "output.bag=ros1", "--set", mapping, *SHORT]) == 0
    msgs = ros1_messages(out / "run.bag")
    assert len(msgs["/rov/ekf/odom"]) == 30  # the EKF at 10 Hz
    guidance = msgs["/rov/guidance"][-1][1]
    assert [d.label for d in guidance.layout.dim][:3] == ["heading", "depth", "speed"]
    assert len(msgs["/rov/rpm"][0][1].data) == 5


def test_a_bad_ros_section_is_one_line(tmp_path, capsys):
    assert main(["run", "demo", "--out", str(tmp_path / "o"), "--set", "ros.publish={nav/truth: 'not a name'}",
                 *SHORT]) == 2
    assert "ros.publish.nav/truth" in capsys.readouterr().err


def test_contacts_go_out_as_gazebo_contacts_states_with_both_names(tmp_path):
    """Driven onto flat_seabed: one gazebo_msgs/ContactsState per step in contact, the vehicle and the
    seabed named, the points of contacts.csv in ENU, their normal forces in `info`."""
    import yaml

    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump({
        "vehicle": "minerva", "world": "flat_seabed", "simulation": {"dt": 0.01, "duration": 3},
        "initial": {"position_ned": [0, 0, 19.0]},
        "inputs": {"rpm": [0, 0, 0, 0, 0], "wrench_body": [0, 0, 300, 0, 0, 0]}}))
    out = tmp_path / "o"
    assert main(["run", str(scenario), "--out", str(out), "--set", "output.bag=ros1", "--no-progress",
                 "--no-plots"]) == 0
    rows = [line.split(",") for line in (out / "contacts.csv").read_text().splitlines()[1:]]
    assert len(rows) > 10
    by_t: dict[int, list] = {}
    for r in rows:
        by_t.setdefault(round(float(r[0]) * 1e9), []).append(r)
    msgs = ros1_messages(out / "run.bag")["/rov/contacts"]
    assert len(msgs) == len(by_t)
    for _, m in msgs:
        stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        want = by_t[stamp]
        assert m.header.frame_id == "odom" and len(m.states) == len({r[1] for r in want})
        state = m.states[0]
        assert state.collision1_name == "rov/base_link" and state.collision2_name == want[0][1]
        points = np.array([(p.x, p.y, p.z) for p in state.contact_positions])
        assert np.abs(points - [(float(r[3]), float(r[2]), -float(r[4])) for r in want]).max() < 1e-6
        forces = [float(f) for f in state.info.removeprefix("normal_force_N: ").split()]
        assert forces == pytest.approx([float(r[5]) for r in want], rel=1e-5)
    check = shutil.which("rosbag") and subprocess.run(["rosbag", "info", str(out / "run.bag")], capture_output=True,
                                                      text=True, timeout=600)
    assert not check or (check.returncode == 0 and "gazebo_msgs/ContactsState" in check.stdout)
    out2 = tmp_path / "o2"
    assert main(["run", str(scenario), "--out", str(out2), "--set", "output.bag=ros2", "--no-progress",
                 "--no-plots"]) == 0
    assert (out2 / "rosbag2" / "metadata.yaml").is_file()
