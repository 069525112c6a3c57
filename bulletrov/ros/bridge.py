"""The simulation as a ROS 1 node (``bulletrov ros``): the run's topics published live (with /clock),
thruster commands and mapped bus topics subscribed, optional lockstep with an external controller.

Commands arrive on rospy's threads and are applied by the loop at the boundaries of periods of simulated
time (``ros.sync_period``): with ``--sync`` the loop publishes the odometry at the boundary and steps the
period only after a command for it arrived; without it the loop applies what has arrived. A command older
than ``ros.command_timeout`` simulated seconds stops the thrusters (and the wrench). A run is one node:
one :class:`RosLink` (registration, publishers, outboxes, /clock) and a :class:`RosNode` per vehicle.

Publishing: each message is serialised once (:mod:`bulletrov.ros.wire`) into its topic's outbox; the
outboxes go out at the end of a period (each period with ``--realtime``, else once
:data:`FLUSH_INTERVAL` of wall time has passed) and before each wait of ``--sync``, one TCPROS write per
connection (length-prefixed frames: the stream rospy would write message by message), in the loop's
thread under rospy's publish lock: a slow subscriber slows the run, the node drops nothing. (rospy's
queued ``publish`` yields to the connection's thread: about 100 us a message, more than a physics step.)
"""

from __future__ import annotations

import contextlib
import struct
import threading
import time
import warnings
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from bulletrov.errors import BulletrovError, ConfigError
from bulletrov.fields import steps_per_period
from bulletrov.ros import convert as cv
from bulletrov.ros.config import RosConfig
from bulletrov.ros.messages import RospyBuilder
from bulletrov.ros.rosenv import import_rospy
from bulletrov.ros.topics import RosTopics
from bulletrov.ros.wire import Ros1Wire, Serializer

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView
    from bulletrov.vehicle_run import VehicleRun
    from bulletrov.world_run import WorldRun


class CommandTimeout(BulletrovError):
    """--sync: no command arrived within the wall-time limit."""


def ros_to_bus(msg: Any, type_name: str) -> Any:
    """A ROS message as a bus value (a WrenchStamped as the body wrench FRD, an Odometry as a NavState)."""
    from bulletrov.control.module import NavState

    if type_name == "std_msgs/Float64MultiArray":
        return np.asarray(msg.data, dtype=float)
    if type_name in ("std_msgs/Float64", "std_msgs/Float32", "std_msgs/String"):
        return msg.data
    if type_name == "geometry_msgs/WrenchStamped":
        f, m = msg.wrench.force, msg.wrench.torque
        return np.array([f.x, -f.y, -f.z, m.x, -m.y, -m.z])
    if type_name == "nav_msgs/Odometry":
        return NavState.from_state(cv.state_from_odometry(msg), msg.header.stamp.to_sec())
    raise BulletrovError(f"cannot put a {type_name} message on the bus")


_LENGTH = struct.Struct("<I")
#: free-running, the outboxes go out at the end of a period once this much wall time [s] has passed
FLUSH_INTERVAL = 0.01


@dataclass
class Outbox:
    """One published topic: its rospy publisher, serialiser, header numbering and messages not yet written."""

    publisher: Any
    serialize: Serializer
    seq: int = 0
    pending: list[bytes] = field(default_factory=list)

    def put(self, fields: cv.Fields) -> None:
        self.seq += 1
        body = self.serialize(fields, self.seq)
        self.pending.append(_LENGTH.pack(len(body)))
        self.pending.append(body)

    def flush(self) -> int:
        """Write the pending messages to every connection (one write each); the bytes written."""
        if not self.pending:
            return 0
        data = b"".join(self.pending)
        self.pending.clear()
        impl = self.publisher.impl
        if impl is None or impl.closed:
            return 0
        bad = []
        impl.acquire()
        try:
            for c in impl.connections:
                try:
                    c.write_data(data)
                except Exception:  # (rospy's publish: a broken connection is dropped, see its log)
                    bad.append(c)
            impl.message_data_sent += len(data)
        finally:
            impl.release()
        for c in bad:
            with contextlib.suppress(Exception):
                c.close()
        return len(data)


class RosLink:
    """The node's side of the ROS graph (shared by a fleet's nodes): registration, publishers, outboxes."""

    def __init__(self) -> None:
        self.rospy = import_rospy()
        self.builder = RospyBuilder()
        self.wire = Ros1Wire()
        self._publishers: dict[str, Any] = {}
        self._outboxes: dict[str, Outbox] = {}
        self._dirty: list[Outbox] = []
        self.flushed_at = 0.0  #: time.perf_counter() of the last flush
        self._below: dict[str, list[Any]] = {}  #: per topic: rospy's impl. of the publishers on and below it
        self._statics: dict[str, dict[str, cv.Fields]] = {}  #: latched TFMessage topic -> child frame -> transform
        self.closed = False
        self.cond = threading.Condition()  #: notified with every command that arrives
        self.connected = False

    def connect(self, name: str) -> None:
        """Register with the ROS master (a ConfigError when none answers at ROS_MASTER_URI)."""
        import rosgraph

        if self.connected:
            return
        if not rosgraph.is_master_online():
            raise ConfigError(f"no ROS master at {rosgraph.get_master_uri()} (start roscore, or set "
                              "ROS_MASTER_URI)", "command line", "ROS_MASTER_URI")
        self.rospy.init_node(name, anonymous=False, disable_signals=True)
        self.rospy.set_param("/use_sim_time", True)
        self._drop_own_clock()
        self.connected = True

    def _drop_own_clock(self) -> None:
        """Drop rospy's subscription to /clock (this node makes it and reads no ROS time)."""
        from rospy.impl import simtime

        sub = getattr(simtime, "_clock_sub", None)
        if sub is not None:
            sub.unregister()
            simtime._clock_sub = None

    def publisher(self, topic: str, type_name: str, latch: bool = False) -> Any:
        pub = self._publishers.get(topic)
        if pub is None:
            cls = self.builder.message_class(type_name)
            if latch:
                pub = self.rospy.Publisher(topic, cls, queue_size=10, latch=True)
            else:  # no queue: the outbox writes to the connections itself (see the module docstring)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", SyntaxWarning)  # (rospy's advice to give a queue size)
                    pub = self.rospy.Publisher(topic, cls, queue_size=None)
            self._publishers[topic] = pub
            self._below.clear()
        return pub

    def outbox(self, topic: str, type_name: str) -> Outbox:
        box = self._outboxes.get(topic)
        if box is None:
            if type_name not in self.wire.definitions:
                raise BulletrovError(f"{topic}: no ROS 1 definition of {type_name}")
            box = Outbox(self.publisher(topic, type_name), self.wire.serializer(type_name))
            if box.publisher.data_class._md5sum != self.wire.md5sum(type_name):
                raise BulletrovError(f"{type_name}: the installed message differs from bulletrov's definition (md5 "
                                     f"{box.publisher.data_class._md5sum}, expected {self.wire.md5sum(type_name)})")
            self._outboxes[topic] = box
        return box

    def wants(self, topic: str) -> bool:
        """A topic not published yet, or with a subscriber on it or below it."""
        if self.closed:
            return False
        impls = self._below.get(topic)
        if impls is None:
            impls = self._below[topic] = [p.impl for name, p in self._publishers.items()
                                          if name == topic or name.startswith(topic + "/")]
        if not impls:
            return True
        for impl in impls:  # (rospy's own test in publish: no lock, the list is swapped whole)
            if impl is not None and impl.connections:
                return True
        return False

    def emit(self, topic: str, type_name: str, fields: cv.Fields) -> None:
        if self.closed:
            return
        box = self.outbox(topic, type_name)
        if not box.pending:
            self._dirty.append(box)
        box.put(fields)

    @property
    def published(self) -> int:
        """Messages published (the static transforms and the messages nobody subscribed to left out)."""
        return sum(box.seq for box in self._outboxes.values())

    def flush(self) -> None:
        """Send what was emitted since the last flush."""
        self.flushed_at = time.perf_counter()
        dirty, self._dirty = self._dirty, []
        for box in dirty:
            box.flush()

    def emit_static(self, topic: str, type_name: str, fields: cv.Fields) -> None:
        """A latched message; a static TFMessage topic's transforms accumulate (one per vehicle)."""
        if type_name == "tf2_msgs/TFMessage":
            fields = {"transforms": cv.merge_transforms(self._statics.setdefault(topic, {}), fields["transforms"])}
        self.publisher(topic, type_name, latch=True).publish(self.builder.build(type_name, fields))

    def wait_for_subscribers(self, topic: str, timeout: float) -> bool:
        pub = self.publisher(topic, "nav_msgs/Odometry")
        end = time.monotonic() + timeout
        while pub.get_num_connections() == 0 and time.monotonic() < end:
            time.sleep(0.01)
        return pub.get_num_connections() > 0

    def shutdown(self) -> None:
        if not self.closed:
            self.flush()
        self.closed = True
        for pub in self._publishers.values():
            pub.unregister()
        self.rospy.signal_shutdown("bulletrov: the run ended")


class RosNode(RosTopics):
    """The live bridge of one vehicle: its :class:`RosTopics` through a :class:`RosLink`, its commands from ROS."""

    clock = True

    def __init__(self, ros: RosConfig, n_thrusters: int, link: RosLink | None = None) -> None:
        super().__init__(ros)
        self.link = link if link is not None else RosLink()
        self.rospy = self.link.rospy
        self.builder = self.link.builder
        self.n_thrusters = n_thrusters
        self._cond = self.link.cond
        self._inbox: deque[tuple[str, Any]] = deque()
        self.commands = 0  #: commands received (rpm, wrench or a subscribed bus topic)
        self.rejected: list[str] = []
        self.last_command_t: float | None = None
        self._stopped = False
        self.sync = False  #: lockstep: the odometry goes out at the period boundaries only

    # -- ROS graph --------------------------------------------------------------------------------------
    def connect(self, name: str = "bulletrov") -> None:
        """Register with the ROS master (:meth:`RosLink.connect`) and subscribe to the commands."""
        self.link.connect(name)
        self.subscribe_commands()

    def subscribe_commands(self) -> None:
        """Subscribe to this vehicle's command topics (NS/thrusters/rpm, NS/wrench, ``ros.subscribe``)."""
        from geometry_msgs.msg import WrenchStamped
        from std_msgs.msg import Float64MultiArray

        rospy = self.rospy
        rospy.Subscriber(self.ros.topic("thrusters/rpm"), Float64MultiArray, self._on_rpm, queue_size=100)
        rospy.Subscriber(self.ros.topic("wrench"), WrenchStamped, self._on_wrench, queue_size=100)
        for bus_topic, ros_topic in self.ros.subscribe.items():
            rospy.Subscriber(ros_topic, rospy.AnyMsg, self._on_any, callback_args=bus_topic, queue_size=100)

    def command_topics(self) -> list[str]:
        return [self.ros.topic("thrusters/rpm"), self.ros.topic("wrench"), *self.ros.subscribe.values()]

    def _put(self, item: tuple[str, Any]) -> None:
        with self._cond:
            self._inbox.append(item)
            self.commands += 1
            self._cond.notify_all()

    def _on_rpm(self, msg: Any) -> None:
        rpm = np.asarray(msg.data, dtype=float)
        if rpm.shape != (self.n_thrusters,) or not np.all(np.isfinite(rpm)):
            self.rejected.append(f"{self.ros.topic('thrusters/rpm')}: expected {self.n_thrusters} finite values")
            return
        self._put(("rpm", rpm))

    def _on_wrench(self, msg: Any) -> None:
        w = ros_to_bus(msg, "geometry_msgs/WrenchStamped")
        if np.all(np.isfinite(w)):
            self._put(("wrench", w))

    def _on_any(self, raw: Any, bus_topic: str) -> None:
        type_name = raw._connection_header["type"]
        cls = self.builder.message_class(type_name)
        msg = cls()
        msg.deserialize(raw._buff)
        try:
            self._put(("bus:" + bus_topic, ros_to_bus(msg, type_name)))
        except BulletrovError as e:
            self.rejected.append(f"{bus_topic}: {e}")

    # -- emitting -----------------------------------------------------------------------------------------
    def wants(self, topic: str) -> bool:
        return self.link.wants(topic)

    def emit(self, topic: str, type_name: str, fields: cv.Fields, t: float) -> None:
        self.link.emit(topic, type_name, fields)

    def emit_static(self, topic: str, type_name: str, fields: cv.Fields) -> None:
        self.link.emit_static(topic, type_name, fields)

    def on_start(self, sim: "VehicleView") -> None:
        super().on_start(sim)
        for topic, type_name in self.standard_topics(sim):  # advertised before their first message
            self.link.outbox(topic, type_name)

    def on_rows(self, sim: "VehicleView", rows: Any) -> None:
        if not self.sync:
            super().on_rows(sim, rows)
            return
        if self.clock:  # lockstep: the clock; the odometry at the boundaries
            for k in rows.every(self.stride)[0]:
                self.emit("/clock", *cv.clock(k * rows.dt), k * rows.dt)

    def emit_boundary(self, sim: "VehicleRun") -> None:
        """The odometry and tf at the present step (lockstep: before the command for the next period)."""
        t, x = sim.t, sim.engine.state_ned()
        self.emit(self.ros.topic("odom"), *cv.odometry(t, x, self.name), t)
        self.emit("/tf", "tf2_msgs/TFMessage", {"transforms": [cv.body_transform(t, x, self.name)]}, t)

    # -- commands -----------------------------------------------------------------------------------------
    def apply(self, sim: "VehicleRun") -> None:
        """Put the commands that arrived into the simulation; stop the thrusters after the timeout."""
        while True:
            with self._cond:
                if not self._inbox:
                    break
                kind, value = self._inbox.popleft()
            if kind == "rpm":
                sim.set_rpm(value)
            elif kind == "wrench":
                sim.set_wrench(value)
            else:
                sim.publish(kind[4:], value)
            self.last_command_t = sim.t
            self._stopped = False
        timeout = float(self.ros.command_timeout)
        if timeout > 0 and not self._stopped and self.last_command_t is not None \
                and sim.t - self.last_command_t >= timeout - 1e-9:
            sim.set_rpm(np.zeros(self.n_thrusters))
            sim.set_wrench(np.zeros(6))
            self._stopped = True


# -- the bridge of a run: one vehicle or several --------------------------------------------------------------
def follows_ros(sim: "VehicleView") -> bool:
    """Whether a vehicle's thrusters follow ROS: no control system drives them, or ROS feeds their topic."""
    cfg = sim.scenario.config
    return cfg.control is None or cfg.control.thrusters is None or cfg.control.thrusters in cfg.ros.subscribe


def lockstep_vehicles(fleet: "WorldRun") -> list[str]:
    """The vehicles ``--sync`` waits for: those whose thrusters follow ROS (one vehicle: always it)."""
    if not fleet.several:
        return list(fleet.vehicles)
    waited = [name for name, v in fleet.vehicles.items() if follows_ros(v)]
    if not waited:
        raise ConfigError("--sync: no vehicle's thrusters follow ROS (each has a controller driving them; feed "
                          "one's control.thrusters topic from ROS with its ros.subscribe)", fleet.label,
                          "vehicles")
    return waited


def vehicle_nodes(fleet: "WorldRun", link: RosLink | None = None) -> dict[str, RosNode]:
    """One :class:`RosNode` per vehicle, on one :class:`RosLink`; the first vehicle's publishes /clock."""
    link = link if link is not None else RosLink()
    nodes = {name: RosNode(v.scenario.config.ros, v.model.n_thrusters, link) for name, v in fleet.vehicles.items()}
    frames = {name: f"{n.name}/base_link" for name, n in nodes.items()}
    for i, n in enumerate(nodes.values()):
        n.clock = i == 0
        n.body_names = frames
    return nodes


def run_bridge(fleet: "WorldRun", nodes: dict[str, RosNode], sync: bool = False, realtime: bool = False,
               wait: bool = False) -> None:
    """Drive the run to its end as one ROS node with a :class:`RosNode` attached to each vehicle (``sync``:
    each period waits for the :func:`lockstep_vehicles`; ``wait``: the run waits for a first command)."""
    first = next(iter(nodes.values()))
    ros, link = first.ros, first.link  # (the node's keys are the same for every vehicle)
    label = fleet.label
    period = steps_per_period(1.0 / float(ros.sync_period), fleet.dt, label, "ros.sync_period")
    timeout = float(ros.sync_timeout)
    for n in nodes.values():
        n.sync = sync
    waited = lockstep_vehicles(fleet) if sync else []
    fleet.step(0)  # the run starts: static transforms out, kernels loaded
    link.flush()
    if sync:
        for name in waited:
            topic = nodes[name].ros.topic("odom")
            if not link.wait_for_subscribers(topic, timeout):
                fleet.fail(f"--sync: nothing subscribed to {topic} within {timeout:g} s")
                raise CommandTimeout(fleet.end.error if fleet.end is not None and fleet.end.error else "")
    if wait:
        seen = {name: 0 for name in nodes}  # a command that came while the run started counts
        _publish_boundary(fleet, nodes)
        try:
            _wait_for(nodes, seen, list(nodes), timeout, "--wait", every=False)
        except CommandTimeout as e:
            fleet.fail(str(e))
            raise
    try:
        _fleet_loop(fleet, nodes, period, sync, realtime, waited)
    except KeyboardInterrupt:  # (between two steps: in a wait or the pacing)
        fleet.interrupt()
        raise
    fleet.close_run()
    link.flush()


def _publish_boundary(fleet: "WorldRun", nodes: dict[str, RosNode]) -> None:
    """The clock, then every vehicle's odometry and tf, at the present step."""
    first = next(iter(nodes.values()))
    first.emit("/clock", *cv.clock(fleet.t), fleet.t)
    for name, n in nodes.items():
        n.emit_boundary(fleet.vehicles[name])
    first.link.flush()


def _wait_for(nodes: dict[str, RosNode], seen: dict[str, int], names: list[str], timeout: float, what: str,
              every: bool = True) -> None:
    """Until a command arrived since ``seen`` for every vehicle of ``names`` (``every=False``: for one)."""
    first = next(iter(nodes.values()))
    test = all if every else any

    def arrived() -> bool:
        return test(nodes[name].commands > seen[name] for name in names)

    with first.link.cond:
        if not first.link.cond.wait_for(arrived, timeout=timeout):
            missing = [name for name in names if nodes[name].commands <= seen[name]]
            topics = [t for name in missing for t in nodes[name].command_topics()]
            raise CommandTimeout(f"{what}: no command on {' or '.join(topics)} within {timeout:g} s of wall time")


def _fleet_loop(fleet: "WorldRun", nodes: dict[str, RosNode], period: int, sync: bool, realtime: bool,
                waited: list[str]) -> None:
    first = next(iter(nodes.values()))
    timeout, link = float(first.ros.sync_timeout), first.link
    wall0, t0 = time.perf_counter(), fleet.t
    while not fleet.done:
        if sync:
            seen = {name: n.commands for name, n in nodes.items()}
            _publish_boundary(fleet, nodes)
            try:
                _wait_for(nodes, seen, waited, timeout, f"--sync at t = {fleet.t:g} s")
            except CommandTimeout as e:
                fleet.fail(str(e))
                raise
        for name, n in nodes.items():
            n.apply(fleet.vehicles[name])
        try:
            fleet.step(min(period, fleet.steps - fleet.k))
        except BaseException:
            link.flush()
            raise
        if realtime or time.perf_counter() - link.flushed_at >= FLUSH_INTERVAL:
            link.flush()
        if realtime:
            lag = (time.perf_counter() - wall0) - (fleet.t - t0)
            if lag < 0:
                time.sleep(-lag)
