"""The ROS 1 wire format of bulletrov.ros.wire: the bytes of every message type the bridge sends, against
genpy's own serialisation (Debian's ROS, where installed) and read back by rosbags (always)."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest

from bulletrov.ros import convert as cv
from bulletrov.ros.topics import PLUGIN_SENSOR_TOPICS, SENSOR_TOPICS, bus_message
from bulletrov.ros.wire import Ros1Wire, parse_definitions, ros1_definitions, split_stamp

X = np.array([1.5, -2.0, 12.25, 0.9, 0.1, -0.2, 0.3, 0.3, -0.0, 0.01, 1e-3, -2e-3, 0.5])
X[3:7] /= np.linalg.norm(X[3:7])


def cases() -> list[tuple[str, dict]]:
    """One message of each type, from the converters, with -0.0, NaN, inf, non-ASCII and empty arrays."""
    rgb = np.arange(2 * 4 * 3, dtype=np.uint8).reshape(2, 4, 3)
    return [
        cv.odometry(1.25, X, "rov"), cv.odometry(0.0, X, "rov", pose_var=0.01, twist_var=math.nan),
        ("tf2_msgs/TFMessage", {"transforms": [cv.body_transform(3.000000001, X, "rov")]}),
        ("tf2_msgs/TFMessage", {"transforms": cv.static_transforms("rov", {"imu": (np.zeros(3), np.eye(3))})}),
        ("tf2_msgs/TFMessage", {"transforms": []}),
        cv.imu(0.5, "rov/imu_link", X[:3], X[7:10], np.array([1e-4]), np.array([1e-5, 2e-5, 3e-5])),
        cv.heading(0.5, "rov/heading_link", X[10:13], np.array([1e-3])),
        cv.clock(7.123456789), cv.clock(0.0),
        cv.float_array(X[:5]), cv.float_array([]),
        cv.fluid_pressure(2.0, "rov/depth_link", 101325.0 + 9.81 * 1025 * 12, 4.0),
        cv.range_msg(1.0, "rov/dvl_link", math.nan, 0.1, 30.0), cv.range_msg(1.0, "rov/dvl_link", 7.5, 0.1, 30.0),
        cv.twist_with_covariance(1.0, "rov/dvl_link", X[7:10], np.array([1e-4])),
        cv.point(1.0, "odom", [1.0, -0.0, 3.0]), cv.vector3(1.0, "odom", [0.1, 0.2, -0.3]),
        cv.wrench(1.0, "rov/base_link", [1, 2, 3], [4, 5, 6]),
        cv.image(1.0, "rov/camera_optical", rgb), cv.camera_info(1.0, "rov/camera_optical", 64, 48, 60.0),
        bus_message(3.5, 1.0, "rov"), bus_message("état: ok", 1.0, "rov"),
        bus_message(type("P", (), {"waypoints": [[0, 0, 5], [10, 0, 5]]})(), 2.0, "rov"),
        ("geometry_msgs/PoseStamped", {"header": cv.header(1.0, "odom"),
                                       "pose": cv.odometry(1.0, X, "rov")[1]["pose"]["pose"]}),
        cv.contacts_state(1.0, "rov", [("seabed", [1.0, 2.0, -20.0], 5.0), ("seabed", [1.1, 2.0, -20.0], 4.0),
                                       ("rock", [0.0, -0.0, -19.0], 1.0)]),
        ("geometry_msgs/PoseWithCovarianceStamped", {"header": cv.header(1.0, "odom"),
                                                     "pose": cv.odometry(1.0, X, "rov", 0.5)[1]["pose"]}),
    ]


def test_every_definition_is_read_and_every_type_is_covered():
    defs = ros1_definitions()
    for type_name, d in defs.items():
        types = parse_definitions(d["full_text"], type_name)
        assert type_name in types and types[type_name]
    covered = {t for t, _ in cases()}
    covered |= {t for topics in SENSOR_TOPICS.values() for _, t in topics} | {t for _, t in PLUGIN_SENSOR_TOPICS}
    assert covered <= set(defs) and set(defs) - covered <= {"geometry_msgs/WrenchStamped", "std_msgs/Float64"}


def test_the_bytes_read_back_with_rosbags():
    from rosbags.typesys import get_types_from_msg

    from bulletrov.ros.messages import ros1_typestore

    store = ros1_typestore()
    wire = Ros1Wire()
    for type_name, d in ros1_definitions().items():  # (types rosbags' Noetic store lacks: from our text)
        full = type_name.replace("/", "/msg/")
        if full not in store.fielddefs:
            for section in d["full_text"].split("=" * 80):
                lines = section.strip("\n").splitlines()
                name = full if not lines[0].startswith("MSG: ") else lines.pop(0)[5:].strip().replace("/", "/msg/")
                if name not in store.fielddefs:
                    store.register(get_types_from_msg("\n".join(lines), name))
    odom = store.deserialize_ros1(wire.serialize(*cases()[0], seq=42), "nav_msgs/msg/Odometry")
    assert odom.header.seq == 42 and (odom.header.stamp.sec, odom.header.stamp.nanosec) == (1, 250_000_000)
    assert odom.header.frame_id == "odom" and odom.child_frame_id == "rov/base_link"
    assert odom.pose.pose.position.x == X[1] and odom.pose.pose.position.z == -X[2]
    assert math.copysign(1.0, odom.twist.twist.linear.y) == 1.0  # -(-0.0)
    info = store.deserialize_ros1(wire.serialize(*cv.camera_info(1.0, "c", 64, 48, 60.0)), "sensor_msgs/msg/CameraInfo")
    assert info.K[2] == 31.5 and list(info.D) == [0.0] * 5 and info.distortion_model == "plumb_bob"
    for type_name, fields in cases():
        msg = store.deserialize_ros1(wire.serialize(type_name, fields, 3), type_name.replace("/", "/msg/"))
        assert store.serialize_ros1(msg, type_name.replace("/", "/msg/")) == wire.serialize(type_name, fields, 3)


def test_the_bytes_are_genpys():
    """Field by field as rospy would send them (the header's seq set as rospy's publisher sets it)."""
    if not Path("/usr/lib/python3/dist-packages/genpy").is_dir():
        pytest.skip("Debian's ROS 1 (genpy) is not installed")
    from bulletrov.ros.rosenv import import_rospy

    import_rospy()
    from bulletrov.ros.messages import RospyBuilder

    builder, wire = RospyBuilder(), Ros1Wire()
    for type_name, fields in cases():
        msg = builder.build(type_name, fields)
        if getattr(msg, "_has_header", False):
            msg.header.seq = 7
        buff = io.BytesIO()
        msg.serialize(buff)
        assert wire.serialize(type_name, fields, 7) == buff.getvalue(), type_name
    for type_name in ros1_definitions():
        if type_name.startswith("gazebo_msgs/"):
            continue
        cls = builder.message_class(type_name)
        assert (cls._md5sum, cls._full_text) == (wire.md5sum(type_name), wire.full_text(type_name)), type_name


def test_bad_fields_are_refused():
    wire = Ros1Wire()
    with pytest.raises(ValueError, match="covariance: expected 36 values"):
        wire.serialize("nav_msgs/Odometry", {"pose": {"covariance": [0.0] * 9}})
    with pytest.raises(KeyError, match="no ROS 1 definition"):
        wire.serialize("sensor_msgs/LaserScan", {})
    assert wire.serialize("rosgraph_msgs/Clock", {}) == b"\0" * 8  # a missing field: its default


def test_stamps_round_to_the_nanosecond():
    assert split_stamp(1.0000000004) == (1, 0) and split_stamp(1.9999999996) == (2, 0)
    assert split_stamp(0.3) == (0, 300_000_000) and split_stamp(-0.5) == (-1, 500_000_000)


def test_the_sensor_topic_table_is_what_the_sensors_send(tmp_path):
    """SENSOR_TOPICS (what the node advertises at its start) against the messages of a run's bag."""
    pytest.importorskip("rosbags")
    from rosbags.rosbag1 import Reader

    from bulletrov.cli import main

    out = tmp_path / "o"
    assert main(["run", "seabed_sensors", "--out", str(out), "--set", "output.bag=ros1", "--set",
                 "simulation.duration=1", "--no-progress", "--no-plots"]) == 0
    with Reader(out / "run.bag") as reader:
        types = {c.topic: c.msgtype.replace("/msg/", "/") for c in reader.connections}
    sensors = [t for t in types if t.startswith("/rov/sensors/")]
    assert len(sensors) == 10
    kinds = {"imu": "imu", "dvl": "dvl", "depth": "depth", "altimeter": "altimeter", "heading": "heading",
             "usbl": "usbl", "pose": "pose", "velocity": "velocity"}
    for name, kind in kinds.items():
        for suffix, type_name in SENSOR_TOPICS[kind]:
            assert types[f"/rov/sensors/{name}{suffix}"] == type_name
