"""``bulletrov control SCENARIO``: the scenario's control modules alone, as a ROS 1 node on live topics
(no physics): the thesis' step from the simulator to the vehicle, with the same module classes.

It subscribes to ``NS/odom`` (as ``nav/truth``) and the sensor topics (``NS/sensors/NAME``), ticks the
modules on the odometry's stamps (with ``rosbag play`` of a run they tick where they ticked in it), and
publishes the thruster topic's RPM on ``NS/thrusters/rpm`` and the ``ros.publish`` entries. It ends after
``--duration`` of ROS time, ``--idle`` seconds of wall time without odometry, or on Ctrl-C.
"""

from __future__ import annotations

import argparse
import math
import queue
import sys
import time
from typing import Any

import numpy as np

from bulletrov.errors import ConfigError


def sensor_specs(scenario: Any, dt: float) -> list[Any]:
    """Sensor objects of the scenario for their names, types and mounts (no engine: cameras left out)."""
    from bulletrov.sensors.base import SensorContext
    from bulletrov.registry import SENSORS

    cfg = scenario.config
    ctx = SensorContext(gravity=cfg.environment.gravity, water_density=cfg.environment.water_density, seed=0,
                        raycast=lambda o, d, r: np.full(len(o), math.nan), mounts=scenario.vehicle.mounts)
    out = []
    for sc in scenario.sensors:
        try:
            out.append(SENSORS[sc.type](sc, str(sc.name), ctx, dt))
        except ValueError:  # a camera needs the engine
            continue
    return out


#: the sensor types :func:`sensor_value` takes back from their ROS messages
CONVERTED = ("imu", "depth", "dvl", "heading", "usbl", "altimeter")


def sensor_value(kind: str, msg: Any, rho_g: float) -> tuple[float, dict[str, np.ndarray], bool] | None:
    """A ROS sensor message as the bus message of a bulletrov sensor: (t, {output: value}, valid)."""
    from bulletrov.frames import euler_from_quat, quat_multiply
    from bulletrov.ros.convert import Q_ENU_NED, Q_FLU_FRD
    from bulletrov.sensors.depth import ATMOSPHERE

    t = msg.header.stamp.to_sec()
    flu = lambda v: np.array([v.x, -v.y, -v.z])  # noqa: E731 - FLU <-> FRD is its own inverse
    if kind == "imu":
        return t, {"specific_force": flu(msg.linear_acceleration), "angular_rate": flu(msg.angular_velocity)}, True
    if kind == "depth":
        p = float(msg.fluid_pressure)
        return t, {"depth": np.array([(p - ATMOSPHERE) / rho_g]), "pressure": np.array([p])}, True
    if kind == "dvl":
        v = flu(msg.twist.twist.linear)
        return t, {"velocity": v, "water_velocity": np.full(3, math.nan), "altitude": np.array([math.nan]),
                   "range": np.full(4, math.nan)}, bool(np.all(np.isfinite(v)))
    if kind == "heading":
        q = msg.orientation
        q_enu_s = np.array([q.w, q.x, q.y, q.z])
        q_ned_frd = quat_multiply(quat_multiply(np.array([0.0, -Q_ENU_NED[1], -Q_ENU_NED[2], 0.0]), q_enu_s),
                                  Q_FLU_FRD)
        return t, {"attitude": euler_from_quat(q_ned_frd)}, True
    if kind == "usbl":
        p = msg.pose.pose.position
        pos = np.array([p.y, p.x, -p.z])
        return t, {"position": pos, "range": np.array([float(np.linalg.norm(pos))])}, True
    if kind == "altimeter":
        return t, {"altitude": np.array([msg.range])}, math.isfinite(msg.range)
    return None


def cmd_control(args: argparse.Namespace) -> int:
    from bulletrov.cli_common import EXIT_OK
    from bulletrov.config import load_scenario
    from bulletrov.control.bus import Bus
    from bulletrov.control.module import ModuleContext, NavState, SensorInfo
    from bulletrov.control.system import build_control
    from bulletrov.ros.convert import state_from_odometry
    from bulletrov.ros.bridge import RosNode
    from bulletrov.ros.rosenv import import_rospy
    from bulletrov.ros.topics import SENSOR_TOPICS
    from bulletrov.state import make_state
    from bulletrov.config import build_vehicle_model

    rospy = import_rospy()
    sets = list(args.overrides) + ([f"ros.namespace={args.ns}"] if args.ns else [])
    scenario = load_scenario(args.scenario, sets)
    cfg = scenario.config
    if cfg.control is None:
        raise ConfigError("has no control section: nothing to run", scenario.label, "control")
    dt = float(cfg.simulation.dt)
    model = build_vehicle_model(scenario.vehicle, cfg.environment)
    sensors = sensor_specs(scenario, dt)
    ini = cfg.initial
    x0 = make_state(np.array(ini.position_ned), np.radians(ini.euler_deg), np.array(ini.velocity_body))
    bus = Bus()
    ctx = ModuleContext(dt=dt, n_thrusters=model.n_thrusters, vehicle=model, initial=NavState.from_state(x0),
                        seed=int(cfg.simulation.seed), base_dir=scenario.base_dir,
                        sensors=tuple(SensorInfo(s.name, s.type_name, s.mount_position, s.r_body_sensor)
                                      for s in sensors))
    control = build_control(cfg.control, scenario.plan, scenario.label, ctx, bus)
    node = RosNode(cfg.ros, model.n_thrusters)
    node.connect(name="bulletrov_control_" + cfg.ros.vehicle)
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Float64MultiArray

    inbox: queue.Queue = queue.Queue()
    rospy.Subscriber(cfg.ros.topic("odom"), Odometry, lambda m: inbox.put(("odom", m)), queue_size=1000)
    for s in sensors:
        if s.type_name in CONVERTED:  # subscribed as the simulation publishes it
            cls = node.builder.message_class(SENSOR_TOPICS[s.type_name][0][1])
            rospy.Subscriber(cfg.ros.topic(f"sensors/{s.name}"), cls,
                             lambda m, s=s: inbox.put((s, m)), queue_size=1000)
    rpm_pub = rospy.Publisher(cfg.ros.topic("thrusters/rpm"), Float64MultiArray, queue_size=1000)
    for bus_topic, ros_topic in cfg.ros.publish.items():
        bus.subscribe(bus_topic, lambda m, topic=ros_topic: node._bus(topic, m.value, m.t))
    period = min(s.period for s in control.slots) if control.slots else 1
    rho_g = float(cfg.environment.water_density * cfg.environment.gravity)
    ticks, last_wall = 0, time.monotonic()
    print(f"bulletrov control: {len(control.slots)} modules of {scenario.label} on {cfg.ros.topic('odom')}, "
          f"RPM to {cfg.ros.topic('thrusters/rpm')}", file=sys.stderr, flush=True)
    try:
        while True:
            try:
                what, msg = inbox.get(timeout=0.1)
            except queue.Empty:
                if time.monotonic() - last_wall > args.idle and ticks:
                    break
                continue
            last_wall = time.monotonic()
            if what != "odom":
                value = sensor_value(what.type_name, msg, rho_g)
                if value is not None:
                    bus.publish(f"sensors/{what.name}", value, value[0], what.name, stamp=value[0])
                continue
            t = msg.header.stamp.to_sec()
            k = int(round(t / dt))
            if abs(k * dt - t) > 1e-6 or k % period:
                continue
            rpm = control.tick(k, t, state_from_odometry(msg))
            ticks += 1
            if rpm is not None:
                rpm_pub.publish(Float64MultiArray(data=[float(v) for v in rpm]))
            if args.duration is not None and t >= args.duration - 1e-9:
                break
    except KeyboardInterrupt:
        pass
    finally:
        control.close()
        rospy.signal_shutdown("bulletrov control: done")
    print(f"bulletrov control: {ticks} ticks", file=sys.stderr)
    return EXIT_OK
