"""What a run says on ROS topics: one observer that turns the simulation's events into ROS messages
(the topic table of docs/ros.md; sensors by ``SENSOR_TOPICS``, bus topics by :func:`bus_message`) and
hands them to an emitter: the live node publishes them, the bag recorder writes them, with the same
topics, types and stamps.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from bulletrov.control.module import NavState
from bulletrov.fields import steps_per_period
from bulletrov.frames import quat_from_euler
from bulletrov.observer import Observer, Rows
from bulletrov.ros import convert as cv
from bulletrov.ros.config import RosConfig

if TYPE_CHECKING:
    from bulletrov.sensors.base import Sensor
    from bulletrov.observer import VehicleView


#: the topics of a sensor by its type, below ``NS/sensors/NAME``: (suffix, message type) (:func:`sensor_messages`)
SENSOR_TOPICS: dict[str, tuple[tuple[str, str], ...]] = {
    "imu": (("", "sensor_msgs/Imu"),),
    "depth": (("", "sensor_msgs/FluidPressure"), ("/depth", "std_msgs/Float64")),
    "dvl": (("", "geometry_msgs/TwistWithCovarianceStamped"), ("/altitude", "sensor_msgs/Range")),
    "altimeter": (("", "sensor_msgs/Range"),),
    "heading": (("", "sensor_msgs/Imu"),),
    "usbl": (("", "geometry_msgs/PoseWithCovarianceStamped"),),
    "pose": (("", "geometry_msgs/PoseStamped"),),
    "velocity": (("", "geometry_msgs/TwistWithCovarianceStamped"),),
    "camera": (("/image_raw", "sensor_msgs/Image"), ("/camera_info", "sensor_msgs/CameraInfo")),
    "depth_camera": (("/image_raw", "sensor_msgs/Image"), ("/depth/image_raw", "sensor_msgs/Image"),
                     ("/camera_info", "sensor_msgs/CameraInfo")),
    "sonar": (("/image", "sensor_msgs/Image"), ("/image_fan", "sensor_msgs/Image")),
}
#: sensors seen through an optical frame (z forward, x right, y down: REP-103's camera convention)
OPTICAL_SENSORS = ("camera", "depth_camera")
PLUGIN_SENSOR_TOPICS = (("", "std_msgs/Float64MultiArray"),)


def nav_state_odometry(state: NavState, name: str, frame: str = "odom") -> tuple[str, cv.Fields]:
    """nav_msgs/Odometry of a NavState (an estimate, the truth)."""
    x = np.concatenate([state.p_ned, quat_from_euler(*(float(a) for a in state.euler)), state.nu])
    type_name, fields = cv.odometry(state.t, x, name)
    fields["header"]["frame_id"] = frame
    return type_name, fields


def bus_message(value: Any, t: float, name: str) -> tuple[str, cv.Fields]:
    """A bus value as a ROS message: NavState -> Odometry, a number -> Float64, numbers (arrays, a dataclass's
    fields as labels) -> Float64MultiArray, waypoints -> nav_msgs/Path, anything else -> String."""
    if isinstance(value, NavState):
        return nav_state_odometry(value, name)
    if isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool):
        return "std_msgs/Float64", {"data": float(value)}
    waypoints = getattr(value, "waypoints", None)
    if waypoints is not None:
        poses = [{"header": cv.header(t, "odom"), "pose": {"position": cv.xyz(cv.ned_to_enu(w)),
                                                             "orientation": cv.quaternion([1.0, 0, 0, 0])}}
                 for w in np.asarray(waypoints, dtype=float)]
        return "nav_msgs/Path", {"header": cv.header(t, "odom"), "poses": poses}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        items = [(f.name, getattr(value, f.name)) for f in dataclasses.fields(value)]
        numbers = [(k, float(v)) for k, v in items if isinstance(v, (int, float, np.floating, np.integer))]
        if numbers:
            return "std_msgs/Float64MultiArray", {
                "layout": {"dim": [{"label": k, "size": 1, "stride": 1} for k, _ in numbers], "data_offset": 0},
                "data": [v for _, v in numbers]}
    try:
        arr = np.asarray(value, dtype=float)
        return cv.float_array(arr)
    except (TypeError, ValueError):
        return "std_msgs/String", {"data": str(value)[:10000]}


CONTACTS_TYPE = "gazebo_msgs/ContactsState"


class RosTopics(Observer):
    """Turns a run into ROS messages; subclasses implement :meth:`emit` (and may add the clock)."""

    clock = False  #: publishes /clock (the live node; in a fleet, the first vehicle's only)

    def __init__(self, ros: RosConfig) -> None:
        self.ros = ros
        self.name = ros.vehicle
        self.stride = 1
        #: contact body names as ROS names them (a fleet: another vehicle's name -> ``NAME/base_link``)
        self.body_names: dict[str, str] = {}

    # -- to implement ---------------------------------------------------------------------------------
    def emit(self, topic: str, type_name: str, fields: cv.Fields, t: float) -> None:
        """Send one message (``t``: its stamp, simulated seconds)."""
        raise NotImplementedError

    def emit_static(self, topic: str, type_name: str, fields: cv.Fields) -> None:
        """A latched message (the static transforms)."""
        self.emit(topic, type_name, fields, 0.0)

    def wants(self, topic: str) -> bool:
        """Whether messages on ``topic`` (or below it) go anywhere (the live node: a subscriber; a bag: all)."""
        return True

    def standard_topics(self, sim: "VehicleView") -> list[tuple[str, str]]:
        """(topic, type) of every topic known before the run (``ros.publish`` entries: not before)."""
        out = [("/clock", "rosgraph_msgs/Clock")] if self.clock else []
        out += [(self.ros.topic("odom"), "nav_msgs/Odometry"), ("/tf", "tf2_msgs/TFMessage"),
                (self.ros.topic("thrusters/rpm_applied"), "std_msgs/Float64MultiArray"),
                (self.ros.topic("contacts"), CONTACTS_TYPE)]
        if sim.current.varies:
            out.append((self.ros.topic("current"), "geometry_msgs/Vector3Stamped"))
        for sensor in sim.sensors:
            base = self.ros.topic(f"sensors/{sensor.name}")
            out += [(base + suffix, type_name)
                    for suffix, type_name in SENSOR_TOPICS.get(sensor.type_name, PLUGIN_SENSOR_TOPICS)]
        return out

    # -- observer hooks -------------------------------------------------------------------------------
    def on_start(self, sim: "VehicleView") -> None:
        self.stride = steps_per_period(float(self.ros.rate), sim.dt, sim.scenario.label, "ros.rate")
        self._variances: dict[tuple[str, str], np.ndarray] = {}
        mounts = {s.name: (s.mount_position, s.r_body_sensor) for s in sim.sensors}
        statics = cv.static_transforms(self.name, mounts)
        for s in sim.sensors:
            if s.type_name in OPTICAL_SENSORS:
                statics.append(cv.transform(0.0, f"{self.name}/{s.name}_link", f"{self.name}/{s.name}_optical",
                                            [0, 0, 0], np.array([0.5, -0.5, 0.5, -0.5])))
        self.emit_static("/tf_static", "tf2_msgs/TFMessage", {"transforms": statics})
        for bus_topic, ros_topic in self.ros.publish.items():  # (each run, after reset() too, has a new bus)
            sim.bus.subscribe(bus_topic, lambda m, topic=ros_topic: self._bus(topic, m.value, m.t))
        for s in sim.sensors:  # a sonar's images reach the bus only
            if s.type_name == "sonar":
                sim.bus.subscribe(f"sensors/{s.name}", lambda m, sonar=s: self._sonar(sonar, m.value))

    def _variance(self, sensor: "Sensor", field: str) -> np.ndarray:
        key = (sensor.name, field)
        v = self._variances.get(key)
        if v is None:
            v = self._variances[key] = noise_variance(sensor, field)
        return v

    def _bus(self, topic: str, value: Any, t: float) -> None:
        if not self.wants(topic):
            return
        type_name, fields = bus_message(value, t, self.name)
        self.emit(topic, type_name, fields, t)

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        lay = sim.layout
        steps, data = rows.every(self.stride)
        odom, rpm = self.ros.topic("odom"), self.ros.topic("thrusters/rpm_applied")
        clock = self.clock and self.wants("/clock")
        want_odom, want_tf, want_rpm = self.wants(odom), self.wants("/tf"), self.wants(rpm)
        for k, row in zip(steps, data):
            t = float(k * rows.dt)
            if clock:  # the clock at the odometry's rate
                self.emit("/clock", *cv.clock(t), t)
            x = row[lay.x]
            if want_odom:
                self.emit(odom, *cv.odometry(t, x, self.name), t)
            if want_tf:
                self.emit("/tf", "tf2_msgs/TFMessage", {"transforms": [cv.body_transform(t, x, self.name)]}, t)
            if want_rpm:
                self.emit(rpm, *cv.float_array(row[lay.rpm]), t)

    def on_sensor(self, sim: "VehicleView", sensor: "Sensor", row: list[float]) -> None:
        msg = sensor.last_delivered
        if msg is None:
            return
        t, values, valid = msg
        base = self.ros.topic(f"sensors/{sensor.name}")
        if not self.wants(base):
            return
        for topic, type_name, fields in sensor_messages(sensor, float(t), values, valid, self.name, base,
                                                        self._variance):
            self.emit(topic, type_name, fields, float(t))

    def on_frame(self, sim: "VehicleView", sensor: "Sensor", frame: tuple[float, np.ndarray, np.ndarray]) -> None:
        t, rgb, _ = frame
        base, frame_id = self.ros.topic(f"sensors/{sensor.name}"), f"{self.name}/{sensor.name}_optical"
        if not self.wants(base):
            return
        cfg = sensor.cfg
        self.emit(f"{base}/image_raw", *cv.image(t, frame_id, rgb), t)
        if sensor.type_name == "depth_camera":  # REP-118: 32FC1 depth along the optical axis [m], +inf: no return
            depth = sensor.axial_depth(frame[2]).astype(np.float32)  # type: ignore[attr-defined]
            self.emit(f"{base}/depth/image_raw", *cv.image(t, frame_id, depth), t)
        self.emit(f"{base}/camera_info", *cv.camera_info(t, frame_id, int(cfg.width), int(cfg.height),  # type: ignore[attr-defined]
                                                         float(cfg.fov_deg)), t)  # type: ignore[attr-defined]

    def _sonar(self, sensor: "Sensor", message: tuple[float, dict[str, np.ndarray], bool]) -> None:
        """A sonar's ping: ``image`` its (range bins x beams) echo intensity, 32FC1 (row 0 the nearest bin,
        column 0 the port-most beam), ``image_fan`` the fan picture of DIR/sensors/sonar/ (mono8)."""
        base = self.ros.topic(f"sensors/{sensor.name}")
        if not self.wants(base):
            return
        t, fields, _ = message
        frame_id = f"{self.name}/{sensor.name}_link"
        self.emit(f"{base}/image", *cv.image(float(t), frame_id, fields["intensity"]), float(t))
        self.emit(f"{base}/image_fan", *cv.image(float(t), frame_id, sensor.fan_image(fields["intensity"])),  # type: ignore[attr-defined]
                  float(t))

    def on_contacts(self, sim: "VehicleView", contacts: list[tuple[float, str, float, float, float, float]]) -> None:
        topic = self.ros.topic("contacts")
        if not self.wants(topic):
            return
        by_time: dict[float, list[tuple[str, list[float], float]]] = {}
        names = self.body_names
        for t, body, n, e, d, force in contacts:  # (one message per step in contact)
            by_time.setdefault(float(t), []).append((names.get(body, body), [e, n, -d], float(force)))
        for t, points in by_time.items():
            self.emit(topic, *cv.contacts_state(t, self.name, points), t)

    def on_current(self, sim: "VehicleView", t: float, current_ned: np.ndarray) -> None:
        self.emit(self.ros.topic("current"), *cv.vector3(t, "odom", cv.ned_to_enu(current_ned)), t)


def noise_variance(sensor: "Sensor", field: str) -> np.ndarray:
    """The configured white-noise variance of a sensor field (NaN: unknown)."""
    try:
        return sensor.noise_variance(field)
    except (StopIteration, AttributeError):
        return np.array([math.nan])


def sensor_messages(sensor: "Sensor", t: float, values: dict[str, np.ndarray], valid: bool, name: str,
                    topic: str, variance: Any = noise_variance) -> list[tuple[str, str, cv.Fields]]:
    """The ROS messages of one delivered measurement: [(topic, type, fields)] (``variance``: for covariances)."""
    frame = f"{name}/{sensor.name}_link"
    kind = sensor.type_name
    if kind == "imu":
        return [(topic, *cv.imu(t, frame, values["specific_force"], values["angular_rate"],
                                variance(sensor, "specific_force"), variance(sensor, "angular_rate")))]
    if kind == "depth":
        return [(topic, *cv.fluid_pressure(t, frame, float(values["pressure"][0]), float(variance(sensor, "pressure")[0]))),
                (f"{topic}/depth", "std_msgs/Float64", {"data": float(values["depth"][0])})]
    if kind in ("dvl", "altimeter"):
        cfg = sensor.cfg
        altitude = cv.range_msg(t, frame, float(values["altitude"][0]), float(getattr(cfg, "min_range", 0.0)),
                                float(getattr(cfg, "max_range", 100.0)))
        if kind == "altimeter":
            return [(topic, *altitude)]
        return [(topic, *cv.twist_with_covariance(t, frame, values["velocity"], variance(sensor, "velocity"))),
                (f"{topic}/altitude", *altitude)]
    if kind == "heading":
        return [(topic, *cv.heading(t, frame, values["attitude"], variance(sensor, "attitude")))]
    if kind == "usbl":
        var = variance(sensor, "position")
        p = cv.ned_to_enu(values["position"])
        cov = np.zeros((6, 6))
        cov[:3, :3] = np.diag(np.broadcast_to(var, (3,)))[[1, 0, 2]][:, [1, 0, 2]]
        cov[3:, 3:] = np.diag([-1.0, -1.0, -1.0])
        return [(topic, "geometry_msgs/PoseWithCovarianceStamped", {
            "header": cv.header(t, "odom"),
            "pose": {"pose": {"position": cv.xyz(p), "orientation": cv.quaternion([1.0, 0, 0, 0])},
                     "covariance": cov.ravel().tolist()}})]
    if kind == "pose":
        q = np.asarray(values["orientation"], dtype=float)
        x = np.concatenate([values["position"], q, np.zeros(6)])
        type_name, fields = cv.odometry(t, x, name)
        return [(topic, "geometry_msgs/PoseStamped", {"header": fields["header"], "pose": fields["pose"]["pose"]})]
    if kind == "velocity":
        return [(topic, *cv.twist_with_covariance(t, frame, values["linear"], variance(sensor, "linear")))]
    # a plug-in sensor: its outputs as one flat array, in declared order
    flat = np.concatenate([np.ravel(values[o.name]) for o in sensor.outputs]) if sensor.outputs else np.zeros(0)
    return [(topic, *cv.float_array(flat))]
