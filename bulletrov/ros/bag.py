"""ROS bags of a run, written with rosbags while it goes (no ROS needed): ``DIR/run.bag`` (ROS 1,
uncompressed: Debian's ``rosbag play`` rejects rosbags' LZ4) or ``DIR/rosbag2/`` (ROS 2, MCAP), with the
live node's topics (:mod:`bulletrov.ros.topics`) but /clock. Several vehicles write one :class:`BagFile`.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from bulletrov.errors import ConfigError
from bulletrov.observer import Observer
from bulletrov.ros import convert as cv
from bulletrov.ros.config import RosConfig
from bulletrov.ros.messages import RosbagsBuilder, ros1_typestore, ros2_typestore
from bulletrov.ros.topics import RosTopics
from bulletrov.ros.wire import Ros1Wire, ros1_definitions


def _require_rosbags() -> None:
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise ConfigError("ROS bags need the rosbags library: pip install 'bulletrov[ros]'", "command line",
                          "output.bag") from None


class BagFile:
    """One bag in ``folder``; each message on ``/tf_static`` carries every static transform so far."""

    def __init__(self, folder: Path, kind: str = "ros1") -> None:
        _require_rosbags()
        self.kind = kind
        self.path = Path(folder) / ("run.bag" if kind == "ros1" else "rosbag2")
        self.store = ros1_typestore() if kind == "ros1" else ros2_typestore()
        self.builder = RosbagsBuilder(self.store)  #: (ROS 2; ROS 1 messages go through the wire serialisers)
        self.wire = Ros1Wire()
        self._writer: Any = None
        self._connections: dict[str, Any] = {}
        self._statics: dict[str, dict[str, cv.Fields]] = {}
        self.count = 0

    def open(self) -> None:
        """Start the bag (a bag of an earlier run in its place, after a reset(), is replaced)."""
        if self._writer is not None:
            return
        if self.path.exists():
            shutil.rmtree(self.path) if self.path.is_dir() else self.path.unlink()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.kind == "ros1":
            from rosbags.rosbag1 import Writer

            self._writer = Writer(self.path)
        else:
            from rosbags.rosbag2 import StoragePlugin, Writer

            self._writer = Writer(self.path, version=8, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._statics = {}

    def _connection(self, topic: str, type_name: str, latching: bool = False) -> Any:
        conn = self._connections.get(topic)
        if conn is None:
            msgtype = RosbagsBuilder.full_name(type_name)
            if self.kind == "ros1":  # genpy's full text, so that `rosbag check` sees no migration
                known = ros1_definitions().get(type_name)
                conn = self._writer.add_connection(topic, msgtype, typestore=self.store,
                                                   msgdef=known["full_text"] if known else None,
                                                   md5sum=known["md5sum"] if known else None,
                                                   latching=1 if latching else None)
            else:
                conn = self._writer.add_connection(topic, msgtype, typestore=self.store)
            self._connections[topic] = conn
        return conn

    def write(self, topic: str, type_name: str, fields: cv.Fields, t: float, latching: bool = False) -> None:
        if self._writer is None:
            return
        conn = self._connection(topic, type_name, latching)
        if self.kind == "ros1" and type_name in self.wire.definitions:  # the bytes the live node sends
            data = self.wire.serialize(type_name, fields)
        else:
            msgtype = RosbagsBuilder.full_name(type_name)
            msg = self.builder.build(type_name, fields)
            data = (self.store.serialize_ros1(msg, msgtype) if self.kind == "ros1"
                    else self.store.serialize_cdr(msg, msgtype))
        # (a message at t = 0 is recorded at 1 ns: rosbag play starts at ros::TIME_MIN and would skip it)
        self._writer.write(conn, max(1, int(round(t * 1e9))), data)
        self.count += 1

    def write_static(self, topic: str, type_name: str, fields: cv.Fields) -> None:
        if type_name == "tf2_msgs/TFMessage":
            fields = {"transforms": cv.merge_transforms(self._statics.setdefault(topic, {}), fields["transforms"])}
        self.write(topic, type_name, fields, 0.0, latching=True)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            self._connections.clear()


class BagRecorder(RosTopics):
    """Writes every ROS message of one vehicle's run into a bag in ``folder``, or into ``file`` (a fleet's)."""

    def __init__(self, folder: Path, ros: RosConfig, kind: str = "ros1", file: BagFile | None = None) -> None:
        _require_rosbags()
        super().__init__(ros)
        self.own = file is None
        self.file = file if file is not None else BagFile(folder, kind)
        self.kind = self.file.kind
        self.path = self.file.path

    @property
    def count(self) -> int:
        return self.file.count

    def on_start(self, sim: Any) -> None:
        if self.own:
            self.file.open()
        super().on_start(sim)

    def emit(self, topic: str, type_name: str, fields: cv.Fields, t: float, latching: bool = False) -> None:
        self.file.write(topic, type_name, fields, t, latching)

    def emit_static(self, topic: str, type_name: str, fields: cv.Fields) -> None:
        self.file.write_static(topic, type_name, fields)

    def on_end(self, sim: Any, end: Any) -> None:
        if self.own:
            self.file.close()


class FleetBag(Observer):
    """The fleet's side of its one bag: opened before the vehicles' recorders write, closed after them."""

    def __init__(self, file: BagFile) -> None:
        self.file = file

    def on_start(self, fleet: Any) -> None:
        self.file.open()

    def on_end(self, fleet: Any, end: Any) -> None:
        self.file.close()
