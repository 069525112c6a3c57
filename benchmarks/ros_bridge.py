"""Speed of the ROS bridge (issue 10), against a real rosmaster started here on a free port.

Prints medians of interleaved repeats:
- lockstep: `bulletrov ros demo --sync` with an external rospy controller answering each odometry
  message with a wrench (10 Hz control, 100 Hz physics), simulated seconds per wall second of the loop;
- publishing: seabed_sensors free-running as a node, with nobody subscribed (a topic nobody listens to
  costs nothing) and with `rosbag record -a` taking every topic, against `bulletrov run` of it (the
  loop's wall time from each run's summary.json, so start-up is left out), and the ratios.

    python benchmarks/ros_bridge.py [--repeats 3] [--duration 120]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
import xmlrpc.client
from pathlib import Path

CONTROLLER = textwrap.dedent('''
    from bulletrov.ros.rosenv import import_rospy
    rospy = import_rospy()
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    rospy.init_node("bench_controller")
    pub = rospy.Publisher("/rov/wrench", WrenchStamped, queue_size=10)
    def on_odom(m):
        w = WrenchStamped()
        w.header.stamp = m.header.stamp
        w.wrench.force.z = 400.0 * (-7.0 - m.pose.pose.position.z) - 800.0 * m.twist.twist.linear.z
        pub.publish(w)
    rospy.Subscriber("/rov/odom", Odometry, on_odom, queue_size=10)
    rospy.spin()
''')


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def loop_rate(out: Path) -> float:
    s = json.loads((out / "summary.json").read_text())
    return float(s["simulated_time"]) / float(s["wall_time"])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=120.0)
    args = ap.parse_args()
    d = Path(tempfile.mkdtemp())
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1", ROS_HOME=str(d / "ros"))
    master = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    proxy = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
    while True:
        try:
            proxy.getPid("/bench")
            break
        except OSError:
            time.sleep(0.05)
    (d / "pd.py").write_text(CONTROLLER)
    base = [sys.executable, "-m", "bulletrov"]
    common = ["--set", f"simulation.duration={args.duration:g}", "--no-plots", "--no-progress", "--overwrite"]
    rates: dict[str, list[float]] = {"sync": [], "ros": [], "record": [], "run": []}
    node = [*base, "ros", "seabed_sensors", "--set", "ros.command_timeout=0"]
    try:
        controller = subprocess.Popen([sys.executable, str(d / "pd.py")], env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL)
        for i in range(args.repeats):
            out = d / f"sync{i}"
            subprocess.run([*base, "ros", "demo", "--sync", "--set", "inputs.rpm=[0, 0, 0, 0, 0]", *common, "--out",
                            str(out)], env=env, check=True, stdout=subprocess.DEVNULL)
            rates["sync"].append(loop_rate(out))
        controller.send_signal(signal.SIGINT)  # (it would subscribe to the odometry of the runs below)
        controller.wait(timeout=10)
        for i in range(args.repeats):
            for key, cmd in (("ros", node), ("record", node), ("run", [*base, "run", "seabed_sensors"])):
                out = d / f"{key}{i}"
                recorder = None
                if key == "record":
                    recorder = subprocess.Popen(["rosbag", "record", "-a", "-O", str(d / "all.bag")], env=env,
                                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                    time.sleep(2.0)  # (it subscribes to topics as they appear)
                subprocess.run([*cmd, *common, "--out", str(out)], env=env, check=True, stdout=subprocess.DEVNULL)
                if recorder is not None:
                    recorder.send_signal(signal.SIGINT)
                    recorder.wait(timeout=30)
                rates[key].append(loop_rate(out))
    finally:
        master.send_signal(signal.SIGTERM)
        master.wait(timeout=10)
    m = {k: statistics.median(v) for k, v in rates.items()}
    print(f"ROS bridge benchmark, medians of {args.repeats} repeats, {args.duration:g} s simulated each")
    print(f"  lockstep with an external rospy controller (10 Hz control, 100 Hz physics): {m['sync']:.0f}x real time")
    print(f"  seabed_sensors: bulletrov run {m['run']:.0f}x real time; as a node with no subscriber {m['ros']:.0f}x "
          f"({m['run'] / m['ros']:.2f}x the plain run's time); with rosbag record -a on every topic "
          f"{m['record']:.0f}x ({m['run'] / m['record']:.2f}x)")


if __name__ == "__main__":
    main()
