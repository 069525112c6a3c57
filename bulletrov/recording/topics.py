"""Record the control bus to ``DIR/topics.mcap`` (the thesis' wish for rosbag, section 8.8).

Every message on a recorded topic becomes an MCAP message (JSON, with a JSON schema inferred from the
first message) stamped with the simulated time, for Foxglove, the ``mcap`` library or ``bulletrov
topics``. A sensor sample is recorded once, when it is new; a large message that did not change (a path
republished every tick) once per change. The file is written in chunks while the run goes (at least
every second); a file cut short still gives its complete chunks to :func:`read_topics`.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import json
import math
import time
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
from mcap.reader import make_reader
from mcap.writer import Writer

from bulletrov.observer import Observer, RunEnd

if TYPE_CHECKING:
    from bulletrov.control.bus import Message
    from bulletrov.observer import VehicleView

FLUSH_PERIOD = 1.0  #: [s] of wall time between chunks written to disk

#: encoded messages larger than this [bytes] are skipped while unchanged
UNCHANGED_LIMIT = 512


def encode(value: Any) -> Any:
    """A JSON-compatible form of a bus payload (objects, lists; non-finite numbers as null)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: encode(getattr(value, f.name)) for f in dataclasses.fields(value) if f.name != "path"}
    if isinstance(value, dict):
        return {str(k): encode(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "iub" or (value.dtype.kind == "f" and np.isfinite(value).all()):
            return value.tolist()  # the common case, without visiting each element
        return encode(value.tolist())
    if isinstance(value, (list, tuple)):
        return [encode(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    return repr(value)


def json_schema(obj: Any) -> dict[str, Any]:
    """A JSON schema describing ``obj`` (types of its fields, recursively)."""
    if isinstance(obj, dict):
        return {"type": "object", "properties": {k: json_schema(v) for k, v in obj.items()}}
    if isinstance(obj, list):
        return {"type": "array", "items": json_schema(obj[0]) if obj else {}}
    if isinstance(obj, bool):
        return {"type": "boolean"}
    if isinstance(obj, (int, float)) or obj is None:
        return {"type": ["number", "null"]}
    return {"type": "string"}


def _is_sensor_sample(value: Any) -> bool:
    return isinstance(value, tuple) and len(value) == 3 and isinstance(value[1], dict)


class TopicRecorder:
    """Writes the messages of the topics matching ``patterns`` (shell-style, ``*`` for all)."""

    def __init__(self, path: Path, patterns: list[str]) -> None:
        self.path = Path(path)
        self.patterns = list(patterns)
        self._stream: IO[bytes] | None = None
        self._writer: Writer | None = None
        self._channels: dict[str, int] = {}
        self._last: dict[str, Any] = {}  # per topic: the last sensor stamp or large encoded message
        self.counts: dict[str, int] = {}
        self._last_flush = time.perf_counter()

    def wants(self, topic: str) -> bool:
        return any(fnmatch.fnmatchcase(topic, p) for p in self.patterns)

    def _open(self) -> Writer:
        if self._writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream = open(self.path, "wb")
            self._writer = Writer(self._stream)
            self._writer.start(profile="", library="bulletrov")
        return self._writer

    def record(self, topic: str, value: Any, t: float, publisher: str = "") -> None:
        """One message published on the bus at simulated time t [s]."""
        if not self.wants(topic):
            return
        if _is_sensor_sample(value):
            if self._last.get(topic) == value[0]:
                return
            self._last[topic] = value[0]
            stamp, values, valid = value  # a sensor's sample as one object
            obj = {"stamp": float(stamp), **{k: encode(v) for k, v in values.items()}, "valid": bool(valid)}
        else:
            obj = encode(value)
            if not isinstance(obj, dict):
                obj = {"value": obj}
        data = json.dumps(obj, separators=(",", ":")).encode()
        if len(data) > UNCHANGED_LIMIT and not _is_sensor_sample(value):
            if self._last.get(topic) == data:
                return
            self._last[topic] = data
        writer = self._open()
        channel = self._channels.get(topic)
        if channel is None:
            schema = writer.register_schema(name=topic, encoding="jsonschema",
                                            data=json.dumps(json_schema(obj)).encode())
            channel = writer.register_channel(topic=topic, message_encoding="json", schema_id=schema,
                                              metadata={"publisher": publisher})
            self._channels[topic] = channel
        ns = int(round(t * 1e9))
        writer.add_message(channel_id=channel, log_time=ns, publish_time=ns, data=data,
                           sequence=self.counts.get(topic, 0))
        self.counts[topic] = self.counts.get(topic, 0) + 1
        now = time.perf_counter()
        if now - self._last_flush >= FLUSH_PERIOD:
            writer.flush()  # a finished chunk on disk
            self._last_flush = now

    def close(self) -> None:
        """Finish the file (also after a crashed run: what was recorded stays readable)."""
        if self._writer is not None:
            self._writer.finish()
            self._writer = None
        if self._stream is not None:
            self._stream.close()
            self._stream = None


class TopicObserver(Observer):
    """Records the bus of a run to ``path`` (topics matching ``patterns``)."""

    def __init__(self, path: Path, patterns: list[str]) -> None:
        self.path = Path(path)
        self.patterns = list(patterns)
        self.recorder: TopicRecorder | None = None

    def on_start(self, sim: "VehicleView") -> None:
        self.recorder = TopicRecorder(self.path, self.patterns)
        rec = self.recorder

        def record(msg: "Message") -> None:
            rec.record(msg.topic, msg.value, msg.t, msg.publisher)

        self._unsubscribe = sim.bus.subscribe("*", record)

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        self._unsubscribe()
        if self.recorder is not None:
            self.recorder.close()


def read_topics(path: Path, topics: list[str] | None = None) -> dict[str, list[tuple[float, dict[str, Any]]]]:
    """{topic: [(t [s], message), ...]} of a recorded file (cut short: up to where it breaks off)."""
    out: dict[str, list[tuple[float, dict[str, Any]]]] = {}
    try:
        with open(path, "rb") as f:
            for _, channel, message in make_reader(f).iter_messages(topics=topics):
                out.setdefault(channel.topic, []).append((message.log_time * 1e-9, json.loads(message.data)))
        return out
    except Exception:  # no summary at the end: the file was cut short; read it record by record
        return _read_truncated(path, topics)


def _read_truncated(path: Path, topics: list[str] | None) -> dict[str, list[tuple[float, dict[str, Any]]]]:
    from mcap.records import Channel, Message as McapMessage
    from mcap.stream_reader import StreamReader

    out: dict[str, list[tuple[float, dict[str, Any]]]] = {}
    channels: dict[int, str] = {}
    with open(path, "rb") as f:
        if f.read(8) != b"\x89MCAP0\r\n":
            raise ValueError("not an MCAP recording")
        f.seek(0)
        records = StreamReader(f, record_size_limit=1 << 28).records
        try:
            for record in records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, McapMessage):
                    topic = channels.get(record.channel_id)
                    if topic is not None and (topics is None or topic in topics):
                        out.setdefault(topic, []).append((record.log_time * 1e-9, json.loads(record.data)))
        except Exception:  # where the file breaks off
            pass
    return out


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Nested objects and lists as flat columns: ``p_ned_1``, ``values.depth_1`` style names."""
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            out.update(flatten(v, f"{prefix}{k}" if not prefix else f"{prefix}.{k}"))
        return out
    if isinstance(obj, list):
        if len(obj) == 1 and not isinstance(obj[0], (list, dict)):
            return {prefix: obj[0]}
        out = {}
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}_{i + 1}"))
        return out
    return {prefix or "value": obj}
