"""The ROS bridge of several vehicles (issue 13 part 3 on issue 10's bridge): one node, each vehicle's
topics under NS/NAME, tf frames NAME/..., each vehicle's commands its own, lockstep waiting for the
vehicles whose thrusters follow ROS, and one bag of all of them. The live cases run against a real
rosmaster started here on a free port of 127.0.0.1 and stopped by its PID."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from bulletrov.config import load_any

HAVE_ROS = shutil.which("rosmaster") is not None and Path("/usr/lib/python3/dist-packages/rospy").is_dir()
live = pytest.mark.skipif(not HAVE_ROS, reason="Debian's ROS 1 is not installed (apt line in docs/ros.md)")


from rosmaster import PATIENCE, WAIT_LONG, finish, node, subscribed  # the ros_env fixture comes from rosmaster too (conftest.py)
from conftest import stderr_lines


def stop(p: subprocess.Popen) -> None:
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
    finish(p)


def two_minervas(**rov2) -> dict:
    """Two Minervas 20 m apart, rov1 on open-loop RPM, rov2 without inputs of its own."""
    return {"world": "open_water", "simulation": {"dt": 0.01, "duration": 10}, "output": {"rate": 10},
            "vehicles": [{"name": "rov1", "vehicle": "minerva", "initial": {"position_ned": [0, 0, 5]},
                          "inputs": {"rpm": [0, 0, 0, 500, 500]}},
                         {"name": "rov2", "vehicle": "minerva", "initial": {"position_ned": [0, 20, 6]}, **rov2}]}


def rows(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1)


# -- the ros: section of several vehicles (no ROS needed) ---------------------------------------------------
def test_each_vehicle_gets_its_namespace_and_its_own_ros_entries(tmp_path):
    doc = two_minervas(ros={"subscribe": {"rpm/external": "ctl/rpm"}, "publish": {"nav/truth": "/truth2"},
                            "command_timeout": 0})
    doc["ros"] = {"rate": 25, "command_timeout": 2}
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(doc))
    rov1, rov2 = (m.config.ros for _, m in load_any(tmp_path / "f.yaml").members)
    assert (rov1.namespace, rov2.namespace) == ("/rov1", "/rov2") and (rov1.vehicle, rov2.vehicle) == ("rov1", "rov2")
    assert rov1.rate == rov2.rate == 25 and (rov1.command_timeout, rov2.command_timeout) == (2, 0)
    assert rov2.subscribe == {"rpm/external": "/rov2/ctl/rpm"} and rov2.publish == {"nav/truth": "/truth2"}
    rov1, rov2 = (m.config.ros for _, m in load_any(tmp_path / "f.yaml", ["ros.namespace=/sim"]).members)
    assert rov2.topic("odom") == "/sim/rov2/odom" and rov2.subscribe["rpm/external"] == "/sim/rov2/ctl/rpm"


@pytest.mark.parametrize("entry, top, key", [
    ({"ros": {"rate": 10}}, None, "vehicles.1.ros.rate"),
    ({"ros": {"nope": 1}}, None, "vehicles.1.ros.nope"),
    ({"ros": {"command_timeout": -1}}, None, "vehicles.1.ros.command_timeout"),
    ({"ros": {"subscribe": {"rpm/x": "9bad"}}}, None, "vehicles.1.ros.subscribe"),
    ({}, {"publish": {"nav/truth": "/t"}}, "ros.publish"),
])
def test_a_bad_ros_entry_is_one_line_naming_the_key(tmp_path, capsys, entry, top, key):
    doc = two_minervas(**entry)
    if top is not None:
        doc["ros"] = top
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(doc))
    code = main(["run", str(tmp_path / "f.yaml"), "--out", str(tmp_path / "o"), "--no-plots", "--no-progress"])
    err = stderr_lines(capsys.readouterr().err)
    assert code == 2 and len(err) == 1 and key in err[0] and "f.yaml" in err[0], err


def test_one_bag_holds_every_vehicles_topics_and_contacts_name_both_bodies(tmp_path):
    """output.bag with vehicles: one DIR/run.bag, each vehicle's odometry (its timeseries) under its
    namespace, one latched /tf_static with every vehicle's frames, contacts of the head-on collision in
    each vehicle's NS/NAME/contacts naming the other vehicle's base_link."""
    from test_ros_bags import ros1_messages

    out = tmp_path / "o"
    assert main(["run", "two_rovs_collide", "--out", str(out), "--set", "output.bag=ros1", "--set",
                 "simulation.duration=12", "--no-plots", "--no-progress"]) == 0
    msgs = ros1_messages(out / "run.bag")
    for name in ("rov1", "rov2"):
        ts = {round(r[0], 6): r for r in rows(out / name / "timeseries.csv")}
        odom = msgs[f"/{name}/odom"]
        assert len(odom) == 601 and all(m.child_frame_id == f"{name}/base_link" for _, m in odom)
        for _, m in odom[::25]:
            r = ts[round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 6)]
            p = m.pose.pose.position
            assert (p.x, p.y, p.z) == pytest.approx((r[2], r[1], -r[3]), abs=1e-7)  # (the csv: 10 digits)
    statics = msgs["/tf_static"][-1][1].transforms
    assert {t.child_frame_id for t in statics} == {"odom_ned", "rov1/base_link_frd", "rov2/base_link_frd"}
    for name, other in (("rov1", "rov2"), ("rov2", "rov1")):
        states = [s for _, m in msgs[f"/{name}/contacts"] for s in m.states]
        assert states and {(s.collision1_name, s.collision2_name) for s in states} == \
            {(f"{name}/base_link", f"{other}/base_link")}


# -- live ----------------------------------------------------------------------------------------------------
COLLECTOR = textwrap.dedent('''
    """Collects /rov1/odom, /rov2/odom and /tf_static; writes them as JSON on SIGINT. Says "subscribed",
    then, given a line on stdin (the node is up), "connected" once each subscription has its publisher."""
    import json, signal, sys, time
    from bulletrov.ros.rosenv import import_rospy
    rospy = import_rospy()
    from nav_msgs.msg import Odometry
    from tf2_msgs.msg import TFMessage

    got = {"rov1": [], "rov2": [], "static": []}
    rospy.init_node("collector", disable_signals=True)
    subs = [rospy.Subscriber(f"/{name}/odom", Odometry, lambda m, name=name: got[name].append(
                [m.header.stamp.to_sec(), m.header.frame_id, m.child_frame_id, m.pose.pose.position.x,
                 m.pose.pose.position.y, m.pose.pose.position.z]), queue_size=None) for name in ("rov1", "rov2")]
    subs.append(rospy.Subscriber("/tf_static", TFMessage,
                                 lambda m: got["static"].extend(t.child_frame_id for t in m.transforms)))
    print("subscribed", flush=True)
    sys.stdin.readline()
    deadline = time.monotonic() + float(sys.argv[2])
    while not all(s.get_num_connections() for s in subs) and time.monotonic() < deadline:
        time.sleep(0.05)
    print("connected" if all(s.get_num_connections() for s in subs) else "not connected", flush=True)
    try:
        signal.sigwait([signal.SIGINT])
    finally:
        json.dump(got, open(sys.argv[1], "w"))
''')


@live
def test_two_vehicles_publish_on_their_namespaces_and_a_command_moves_only_its_vehicle(ros_env, tmp_path):
    """`bulletrov ros` of two vehicles, started by a latched command on /rov2/thrusters/rpm: each
    vehicle's odometry is its own timeseries under its namespace and frames, the command drives rov2 as
    the same RPM in the file does, and rov1 runs exactly as without ROS."""
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(two_minervas()))
    (tmp_path / "want.yaml").write_text(yaml.safe_dump(two_minervas(inputs={"rpm": [0, 0, 0, 700, 1000]})))
    assert main(["run", str(tmp_path / "want.yaml"), "--out", str(tmp_path / "ref"), "--no-plots",
                 "--no-progress"]) == 0
    (tmp_path / "c.py").write_text(COLLECTOR)
    collector = subprocess.Popen([sys.executable, str(tmp_path / "c.py"), str(tmp_path / "got.json"), str(PATIENCE)],
                                 env=ros_env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                 text=True)
    pub = None
    try:
        assert collector.stdout.readline().strip() == "subscribed"
        p = node(ros_env, str(tmp_path / "f.yaml"), "--wait", "--set", "ros.command_timeout=0", *WAIT_LONG, "--out",
                 str(tmp_path / "o"), cwd=tmp_path)
        subscribed(ros_env, "/rov2/thrusters/rpm", p)  # the node is up, waiting for its command
        collector.stdin.write("go\n")
        collector.stdin.flush()
        assert collector.stdout.readline().strip() == "connected"  # (before the run goes)
        pub = subprocess.Popen(["rostopic", "pub", "-1", "--latch", "/rov2/thrusters/rpm",
                                "std_msgs/Float64MultiArray", "{data: [0, 0, 0, 700, 1000]}"], env=ros_env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        code, out, err = finish(p)
        assert code == 0, err
        assert "commands: rov1 0, rov2 1" in out
    finally:
        stop(collector)
        if pub is not None:
            stop(pub)
    a1, b1 = rows(tmp_path / "ref" / "rov1" / "timeseries.csv"), rows(tmp_path / "o" / "rov1" / "timeseries.csv")
    a2, b2 = rows(tmp_path / "ref" / "rov2" / "timeseries.csv"), rows(tmp_path / "o" / "rov2" / "timeseries.csv")
    assert a1.shape == b1.shape == a2.shape == b2.shape and b2[-1, 0] == 10.0
    assert np.array_equal(a1[:, :13], b1[:, :13])  # rov1 as without ROS
    assert (b2[:, 16] == 700).all() and (b2[:, 17] == 1000).all()  # rov2 on the command from the start
    assert np.abs(a2[:, 1:4] - b2[:, 1:4]).max() < 1e-3 and b2[-1, 1] > 1.0
    got = json.loads((tmp_path / "got.json").read_text())
    assert {"odom_ned", "rov1/base_link_frd", "rov2/base_link_frd"} <= set(got["static"])
    for name, ts in (("rov1", b1), ("rov2", b2)):
        by_t = {int(round(r[0] * 10)): r for r in ts}
        matched = 0
        for t, frame, child, e, n, u in got[name]:
            assert frame == "odom" and child == f"{name}/base_link"
            k = t * 10
            if abs(k - round(k)) < 1e-6 and int(round(k)) in by_t:
                r = by_t[int(round(k))]
                assert (e, n, -u) == pytest.approx((r[2], r[1], r[3]), abs=1e-7)  # (the csv: 10 digits)
                matched += 1
        assert matched >= 90, (name, matched)  # (101 rows; the odometry at 50 Hz)


CONTROLLER = textwrap.dedent('''
    """A depth PD for rov2 on /rov2/odom, answering each odometry message with a body wrench."""
    from bulletrov.ros.rosenv import import_rospy
    rospy = import_rospy()
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry

    rospy.init_node("rov2_depth")
    pub = rospy.Publisher("/rov2/wrench", WrenchStamped, queue_size=10)

    def on_odom(m):
        w = WrenchStamped()
        w.header.stamp = m.header.stamp
        w.wrench.force.z = 400.0 * (-7.0 - m.pose.pose.position.z) - 800.0 * m.twist.twist.linear.z
        pub.publish(w)

    rospy.Subscriber("/rov2/odom", Odometry, on_odom, queue_size=10)
    rospy.spin()
''')

DP_ROV1 = {"control": {"thrusters": "rpm/dp", "modules": [
    {"type": "dp", "name": "dp", "rate": 10, "setpoint": {"position_ned": [0, 0, 5], "heading_deg": 0}}]}}


def lockstep_fleet(tmp_path: Path) -> Path:
    """rov1 on its own DP (not waited for), rov2 without inputs (its thrusters follow ROS)."""
    doc = two_minervas()
    doc["vehicles"][0] = {"name": "rov1", "vehicle": "minerva", "initial": {"position_ned": [0, 0, 5]}, **DP_ROV1}
    doc["simulation"]["duration"] = 20
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(doc))
    return tmp_path / "f.yaml"


@live
def test_lockstep_waits_for_the_vehicles_that_follow_ros(ros_env, tmp_path):
    """--sync with rov1 on its in-process DP and rov2 driven by a rospy depth PD on /rov2/wrench: every
    period waits for rov2's command only (200 of them in 20 s), rov2 goes to 7 m, rov1 runs as without ROS."""
    f = lockstep_fleet(tmp_path)
    assert main(["run", str(f), "--out", str(tmp_path / "ref"), "--no-plots", "--no-progress"]) == 0
    (tmp_path / "pd.py").write_text(CONTROLLER)
    c = subprocess.Popen([sys.executable, str(tmp_path / "pd.py")], env=ros_env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    try:
        code, out, err = finish(node(ros_env, str(f), "--sync", "--out", str(tmp_path / "o"), cwd=tmp_path))
    finally:
        stop(c)
    assert code == 0, err
    assert "commands: rov1 0, rov2 200" in out
    a1, b1 = rows(tmp_path / "ref" / "rov1" / "timeseries.csv"), rows(tmp_path / "o" / "rov1" / "timeseries.csv")
    assert np.array_equal(a1[:, :13], b1[:, :13])
    b2 = rows(tmp_path / "o" / "rov2" / "timeseries.csv")
    assert abs(b2[-1, 3] - 7.0) < 0.3 and abs(b2[0, 3] - 6.0) < 1e-9


@live
def test_lockstep_without_a_command_names_the_vehicle_waited_for(ros_env, tmp_path):
    f = lockstep_fleet(tmp_path)
    echo = subprocess.Popen(["rostopic", "echo", "/rov2/odom"], env=ros_env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    subscribed(ros_env, "/rov2/odom", echo)  # (the node's 2 s are for the command, not for rostopic to start)
    try:
        code, out, err = finish(node(ros_env, str(f), "--sync", "--set", "ros.sync_timeout=2", "--out",
                                     str(tmp_path / "o"), cwd=tmp_path))
    finally:
        stop(echo)
    lines = stderr_lines(err)
    assert code == 1 and len(lines) == 1 and "/rov2/thrusters/rpm or /rov2/wrench" in lines[0], err
    assert "/rov1/" not in lines[0]
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == "error"


@live
def test_lockstep_with_every_vehicle_on_its_own_controller_is_bad_input(tmp_path):
    doc = two_minervas(**DP_ROV1)
    doc["vehicles"][0].update(DP_ROV1)
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(doc))
    r = subprocess.run([sys.executable, "-m", "bulletrov", "ros", str(tmp_path / "f.yaml"), "--sync", "--out",
                        str(tmp_path / "o"), "--no-plots"], capture_output=True, text=True, timeout=PATIENCE,
                       env=dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9"))
    lines = stderr_lines(r.stderr)
    assert r.returncode == 2 and len(lines) == 1 and "no vehicle's thrusters follow ROS" in lines[0], r.stderr


@live
def test_each_vehicle_has_its_own_command_timeout(ros_env, tmp_path):
    """rov1 (command_timeout 0.5 s in its entry) and rov2 (the node's 0: never) each commanded once,
    paced to the wall clock: rov1's thrusters stop 0.5 s after its command, rov2's run to the end."""
    doc = two_minervas(ros={"command_timeout": 0})
    doc["vehicles"][0]["inputs"] = {}
    doc["vehicles"][0]["ros"] = {"command_timeout": 0.5}
    doc["simulation"]["duration"] = 5
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(doc))
    p = node(ros_env, str(tmp_path / "f.yaml"), "--wait", "--realtime", *WAIT_LONG, "--out", str(tmp_path / "o"),
             cwd=tmp_path)
    for name in ("rov1", "rov2"):
        subscribed(ros_env, f"/{name}/thrusters/rpm", p)  # (the node is waiting: latched commands reach it)
    pubs = [subprocess.Popen(["rostopic", "pub", "-1", "--latch", f"/{name}/thrusters/rpm", "std_msgs/Float64MultiArray",
                              "{data: [0, 0, 0, 700, 1000]}"], env=ros_env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL) for name in ("rov2", "rov1")]
    code, out, err = finish(p)
    for pub in pubs:
        stop(pub)
    assert code == 0, err
    b1, b2 = rows(tmp_path / "o" / "rov1" / "timeseries.csv"), rows(tmp_path / "o" / "rov2" / "timeseries.csv")
    on = b1[b1[:, 16] == 700, 0]
    assert len(on) and 0.4 - 1e-9 <= on[-1] - on[0] <= 0.5 + 1e-9 and (b1[b1[:, 0] > on[-1] + 1e-9, 16] == 0).all()
    assert b1[-1, 0] - on[-1] > 0.5  # (stopped well before the end)
    assert b2[-1, 16] == 700 and b2[-1, 0] == 5.0
