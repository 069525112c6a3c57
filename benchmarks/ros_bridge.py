"""Speed of the ROS bridge (issue 10), against a real rosmaster started here on a free port.

Prints medians of interleaved repeats:
- lockstep: `bulletrov ros demo --sync` with an external rospy controller answering each odometry
  message with a wrench (10 Hz control, 100 Hz physics), simulated seconds per wall second of the loop;
- publishing: seabed_sensors free-running as a node (`--wait`, started by one RPM command once the
  subscribers are connected), with nobody subscribed (a topic nobody listens to costs nothing) and with
  `rosbag record -a` connected to every topic, against `bulletrov run` of it (the loop's wall time from
  each run's summary.json, so start-up and the wait are left out), and the ratios; the CPU time of each
  loop (its process, every thread), which leaves out what the recorder and other work on the machine
  take from the run; the recorded bag's message count against the count the node published.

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


#: `bulletrov` with the CPU time of its loop (time.process_time(): every thread of the process) written to
#: the file BENCH_CPU names: the node's loop (run_node's) or the plain run's (Simulation.run)
TIMED = textwrap.dedent('''
    import os, sys, time
    from bulletrov import simulation
    from bulletrov.ros import live

    def timed(fn):
        def call(*args, **kwargs):
            c0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                with open(os.environ["BENCH_CPU"], "w") as f:
                    f.write(repr(time.process_time() - c0))
        return call

    live._loop = timed(live._loop)
    simulation.Simulation.run = timed(simulation.Simulation.run)
    from bulletrov.cli import main
    sys.exit(main(sys.argv[1:]))
''')


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def loop_rate(out: Path) -> float:
    s = json.loads((out / "summary.json").read_text())
    return float(s["simulated_time"]) / float(s["wall_time"])


def subscribed(proxy: xmlrpc.client.ServerProxy, topics: list[str], node_prefix: str) -> bool:
    """Whether a node named node_prefix* has subscribed to each topic at the master."""
    _, _, (_, subs, _) = proxy.getSystemState("/bench")
    have = {topic for topic, nodes in subs if any(n.startswith(node_prefix) for n in nodes)}
    return all(t in have for t in topics)


def advertised(proxy: xmlrpc.client.ServerProxy, topic: str) -> bool:
    _, _, (pubs, _, _) = proxy.getSystemState("/bench")
    return any(t == topic for t, _ in pubs)


def loop_cpu(env: dict[str, str]) -> float:
    return float(Path(env["BENCH_CPU"]).read_text())


def run_plain(cmd: list[str], env: dict[str, str]) -> float:
    """``bulletrov run ...``; the CPU time of its loop [s]."""
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
    return loop_cpu(env)


def run_node(cmd: list[str], env: dict[str, str], proxy: xmlrpc.client.ServerProxy,
             recorder: str | None) -> tuple[int, float]:
    """The node with --wait; once its topics are up (and the recorder connected to them), one command;
    (the number of messages it published, its CPU time [s])."""
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True)
    topics = ["/rov/odom", "/tf", "/rov/sensors/imu", "/rov/sensors/usbl", "/rov/sensors/depth/depth", "/clock"]
    while p.poll() is None and not advertised(proxy, "/rov/sensors/usbl"):
        time.sleep(0.05)
    while recorder is not None and p.poll() is None and not subscribed(proxy, topics, recorder):
        time.sleep(0.05)
    time.sleep(1.0)  # (the subscriber's TCP connections)
    subprocess.run(["rostopic", "pub", "-1", "/rov/thrusters/rpm", "std_msgs/Float64MultiArray",
                    "{data: [0, 0, 0, 600, 620]}"], env=env, check=True, stdout=subprocess.DEVNULL)
    out, _ = p.communicate()
    if p.returncode != 0:
        raise RuntimeError(f"{cmd} failed")
    return int(out.split(" messages published")[0].split()[-1]), loop_cpu(env)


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
    (d / "timed.py").write_text(TIMED)
    env["BENCH_CPU"] = str(d / "cpu")
    base = [sys.executable, "-m", "bulletrov"]
    common = ["--set", f"simulation.duration={args.duration:g}", "--no-plots", "--no-progress", "--overwrite"]
    rates: dict[str, list[float]] = {"sync": [], "ros": [], "record": [], "run": []}
    recorded: list[int] = []
    published: list[int] = []
    cpu: dict[str, list[float]] = {"run": [], "ros": [], "record": []}
    timed = [sys.executable, str(d / "timed.py")]
    node = [*timed, "ros", "seabed_sensors", "--wait", "--set", "ros.command_timeout=0", "--set", "ros.sync_timeout=60"]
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
            for key in ("run", "ros", "record"):
                out = d / f"{key}{i}"
                if key == "run":
                    cpu[key].append(run_plain([*timed, "run", "seabed_sensors", *common, "--out", str(out)], env))
                elif key == "ros":
                    cpu[key].append(run_node([*node, *common, "--out", str(out)], env, proxy, None)[1])
                else:
                    bag = d / f"all{i}.bag"
                    # (a recorder started on sim time finds new topics only while /clock runs: on wall time,
                    # it subscribes to all of them while the node waits)
                    if proxy.hasParam("/bench", "/use_sim_time")[2]:
                        proxy.deleteParam("/bench", "/use_sim_time")
                    recorder = subprocess.Popen(["rosbag", "record", "-a", "-O", str(bag), "__name:=bench_record"],
                                                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                    n, c = run_node([*node, *common, "--out", str(out)], env, proxy, "/bench_record")
                    published.append(n)
                    cpu[key].append(c)
                    time.sleep(1.0)
                    recorder.send_signal(signal.SIGINT)
                    recorder.wait(timeout=30)
                    while not bag.exists():  # (rosbag's wrapper exits at once; its recorder closes the bag after)
                        time.sleep(0.1)
                    recorded.append(bag_count(bag))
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
    pair = {k: statistics.median(r / v for r, v in zip(rates["run"], rates[k])) for k in ("ros", "record")}
    print(f"  median of the per-repeat ratios (each against the plain run just before it): no subscriber "
          f"{pair['ros']:.2f}x, rosbag record -a {pair['record']:.2f}x")
    loop = {k: statistics.median(v) for k, v in cpu.items()}
    print(f"  CPU time of the loop (all threads of the process): run {loop['run']:.2f} s, node {loop['ros']:.2f} s "
          f"({loop['ros'] / loop['run']:.2f}x), with rosbag record {loop['record']:.2f} s "
          f"({loop['record'] / loop['run']:.2f}x)")
    print(f"  per run: {' '.join(f'{k} ' + '/'.join(f'{v:.0f}' for v in rates[k]) for k in rates)} (x real time)")
    print(f"  messages in each recorded bag: {recorded} of {published} published ("
          "rosbag record's subscriptions keep 100 messages each and drop the oldest "
          "when its writer falls behind a run this much faster than real time)")


def bag_count(bag: Path) -> int:
    info = subprocess.run(["rosbag", "info", "--yaml", "--key=topics", str(bag)], capture_output=True, text=True,
                          check=True).stdout
    import yaml

    return sum(int(t["messages"]) for t in yaml.safe_load(info)
               if not t["topic"].startswith("/rosout") and t["topic"] not in ("/tf_static", "/rov/thrusters/rpm"))


if __name__ == "__main__":
    main()
